"""Support polygons: foot rectangles, their convex hull in double support, ZMP margins."""

from __future__ import annotations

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
