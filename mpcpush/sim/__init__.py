"""The plant: MuJoCo scene, stepping, sensors (one :class:`Measurement` per control step),
perturbations, fall and divergence detection, viewer.

This layer imports nothing from the controllers, the gait, the planners or the jobs. Its data
types (:mod:`~mpcpush.sim.measurement`, :mod:`~mpcpush.sim.objects`) import no MuJoCo, so the
controllers can use them without loading it; the names below are imported on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "FallDetector": "fall", "FallThresholds": "fall",
    "FloorContactSensor": "sensors", "HandForceSensor": "sensors",
    "FloorReaction": "measurement", "JointCommand": "measurement", "Measurement": "measurement",
    "JointMap": "joint_map", "JointMapError": "joint_map",
    "ObjectForce": "perturbations", "ObjectHold": "perturbations", "PelvisPush": "perturbations",
    "Perturbation": "perturbations", "VelocityKick": "perturbations",
    "Plant": "plant", "PlantOptions": "plant",
    "PushedObject": "objects",
    "Scene": "scene",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"{__name__}.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
