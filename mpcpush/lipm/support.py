"""Support polygons: foot rectangles, their convex hull in double support, ZMP margins."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import ConvexHull

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class SupportPolygon:
    """A convex support polygon as counter-clockwise vertices and halfspaces ``A p <= b``.

    The rows of ``A`` are unit outward normals, so ``b - A p`` is the distance of ``p`` to each
    edge line [m].
    """

    vertices: FloatArray  # (k, 2), counter-clockwise
    A: FloatArray  # (k, 2)
    b: FloatArray  # (k,)

    @classmethod
    def from_points(cls, points: ArrayLike) -> SupportPolygon:
        """The convex hull of ``points`` (k, 2)."""
        pts = np.asarray(points, dtype=float)
        hull = ConvexHull(pts)
        v = pts[hull.vertices]  # counter-clockwise for 2-D hulls
        edges = np.roll(v, -1, axis=0) - v
        normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
        normals /= np.linalg.norm(normals, axis=1, keepdims=True)
        return cls(v, normals, np.einsum("ij,ij->i", normals, v))

    def margin(self, p: ArrayLike) -> FloatArray:
        """Signed distance of ZMP point(s) ``p`` (..., 2) to the boundary [m], > 0 inside.

        Exact inside the polygon; outside it is the largest edge-line violation (negative).
        """
        p = np.asarray(p, dtype=float)
        return np.min(self.b - p @ self.A.T, axis=-1)

    @property
    def centroid(self) -> FloatArray:
        """Mean of the vertices [m]."""
        return self.vertices.mean(axis=0)


def foot_corners(center: ArrayLike, length: float, width: float) -> FloatArray:
    """The four sole corners (4, 2) of an axis-aligned foot centred at ``center`` [m]."""
    c = np.asarray(center, dtype=float)
    hl, hw = 0.5 * length, 0.5 * width
    return c + np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]])


def foot_polygon(center: ArrayLike, length: float, width: float) -> SupportPolygon:
    """Single support: the stance sole."""
    return SupportPolygon.from_points(foot_corners(center, length, width))


def double_support_polygon(
    left: ArrayLike, right: ArrayLike, length: float, width: float
) -> SupportPolygon:
    """Double support: the convex hull of both soles."""
    pts = np.vstack([foot_corners(left, length, width), foot_corners(right, length, width)])
    return SupportPolygon.from_points(pts)


def double_support_margin(left: ArrayLike, right: ArrayLike, p: ArrayLike, length: float,
                          width: float) -> FloatArray:
    """:meth:`SupportPolygon.margin` of ``p`` (N, 2) to the double-support polygons of the soles
    centred at ``left`` and ``right`` (N, 2 each), for N rows at once without building hulls.

    The hull of two equal axis-aligned rectangles is the segment between their centres plus
    the rectangle (Minkowski sum): its edge normals are the rectangle's (+-x, +-y) and the two
    normals of the segment, and its support in direction ``n`` is
    ``max(n.left, n.right) + |n_x| length/2 + |n_y| width/2`` [m].
    """
    a, c, q = (np.asarray(x, dtype=float) for x in (left, right, p))
    d = c - a
    norm = np.hypot(d[:, 0], d[:, 1])
    u = np.where(norm[:, None] > 1e-12, np.stack([d[:, 1], -d[:, 0]], axis=1)
                 / np.maximum(norm, 1e-300)[:, None], [1.0, 0.0])
    fixed = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    normals = np.concatenate([np.broadcast_to(fixed, (len(q), 4, 2)), u[:, None], -u[:, None]],
                             axis=1)  # (N, 6, 2)
    support = (np.maximum(np.einsum("nkj,nj->nk", normals, a), np.einsum("nkj,nj->nk", normals, c))
               + 0.5 * length * np.abs(normals[..., 0]) + 0.5 * width * np.abs(normals[..., 1]))
    return np.min(support - np.einsum("nkj,nj->nk", normals, q), axis=1)


_LOCAL_NORMALS = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0]])
"""Outward edge normals of a sole rectangle in its own frame (front, left, back, right)."""


def _rotations(yaw: FloatArray) -> FloatArray:
    """Rotation matrices (N, 2, 2) of the yaws ``yaw`` (N,) [rad]."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack([np.stack([c, -s], axis=-1), np.stack([s, c], axis=-1)], axis=-2)


def soles_margin(p: ArrayLike, centres: Sequence[ArrayLike], yaws: Sequence[ArrayLike],
                 on: Sequence[ArrayLike], length: float, width: float) -> FloatArray:
    """:meth:`SupportPolygon.margin` of the points ``p`` (N, 2) to the hull of the soles that
    are on, for N rows at once: each sole a ``length`` x ``width`` rectangle [m] centred at
    ``centres[i]`` (N, 2) and turned by ``yaws[i]`` (N,) [rad]; ``on[i]`` (N,) bool per row
    (``i`` = 0, 1: left and right).
    NaN where neither sole is on.

    One sole: ``min(length/2 - |d_x|, width/2 - |d_y|)`` with ``d`` the point in the sole's
    frame. Two soles: the edges of their hull are sole edges or bridges from a corner of one
    sole to a corner of the other; every candidate normal ``n`` (4 + 4 sole normals, both
    directions of the 16 bridges) whose line supports all eight corners (``max_c n.c`` equal to
    the line's offset) is an edge, and the margin is ``min (offset - n.p)`` over the edges.
    """
    q = np.asarray(p, dtype=float)
    c = [np.asarray(x, dtype=float) for x in centres]
    rot = [_rotations(np.asarray(y, dtype=float)) for y in yaws]
    mask = [np.asarray(m, dtype=bool) for m in on]
    half = np.array([0.5 * length, 0.5 * width])
    local = np.array([[1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]]) * half
    out = np.full(len(q), np.nan)
    for i in (0, 1):
        single = mask[i] & ~mask[1 - i]
        d = np.einsum("nji,nj->ni", rot[i][single], q[single] - c[i][single])  # R^T (p - c)
        out[single] = np.min(half - np.abs(d), axis=1)
    both = mask[0] & mask[1]
    if not both.any():
        return out
    pb = q[both]
    corners = [cb[both][:, None, :] + np.einsum("nij,kj->nki", r[both], local)
               for cb, r in zip(c, rot, strict=True)]
    normals = [np.einsum("nij,kj->nki", r[both], _LOCAL_NORMALS) for r in rot]  # (M, 4, 2)
    extent = np.tile(half, 2)  # the offset of each sole normal beyond the centre
    offsets = [np.einsum("nkj,nj->nk", n, cb[both]) + extent for n, cb in zip(normals, c, strict=True)]
    bridge = corners[1][:, None, :, :] - corners[0][:, :, None, :]  # (M, 4, 4, 2)
    u = np.stack([bridge[..., 1], -bridge[..., 0]], axis=-1).reshape(len(pb), 16, 2)
    norm = np.linalg.norm(u, axis=-1, keepdims=True)
    u = np.where(norm > 1e-12, u / np.maximum(norm, 1e-300), np.nan)
    base = np.repeat(corners[0], 4, axis=1)  # bridge k = 4 i + j starts at corner i
    u_off = np.einsum("nkj,nkj->nk", u, base)
    n_all = np.concatenate([normals[0], normals[1], u, -u], axis=1)  # (M, 40, 2)
    off_all = np.concatenate([offsets[0], offsets[1], u_off, -u_off], axis=1)
    points = np.concatenate(corners, axis=1)  # (M, 8, 2)
    support = np.einsum("nkj,nmj->nkm", n_all, points).max(axis=-1)
    edge = np.isfinite(off_all) & (support <= off_all + 1e-9)
    gap = np.where(edge, off_all - np.einsum("nkj,nj->nk", n_all, pb), np.inf)
    out[both] = gap.min(axis=1)
    return out
