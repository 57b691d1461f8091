"""The palm force's chatter in the default push, side by side: the box's contact parameters
(``solimp``, ``solref``), the arms' servo gains and the impedance's discretisation (issue 23,
"a quiet contact").

Each variant runs the default push (5 kg, mu 0.3) for ``--duration`` seconds (default 4: the
first pushing phase, whose steady part is 1.7-3.2 s) and reports the figures of
``docs/metrics.md``: the palms' mean force along x during the steady push, the RMS of its
departure from its 50 ms mean and their ratio (:func:`mpcpush.jobs.metrics.palm_force_chatter`),
with the box's sinking into the floor. The variants change the compiled MuJoCo model at the
first control step, before the palms touch the box (a hook of :func:`~mpcpush.jobs.push.run_push`),
or, for the impedance, integrate eq (3) with the damping taken implicitly
(``m (v1 - v0) / dt + c v1 = f_xd - f_x``, ``x1 = x0 + dt v1``) in place of eq (4)'s explicit
difference. One run at a time (about 4 s of CPU each).

Run ``python bench/palm_chatter.py [--duration S]``.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from contextlib import contextmanager
from typing import Any

import mujoco
import numpy as np

from mpcpush.control.impedance import ArmImpedance
from mpcpush.jobs.metrics import palm_force_chatter, steady_push
from mpcpush.jobs.push import PushOptions, run_push
from mpcpush.sim.objects import OBJECT_GEOM

ARM_JOINTS = ("shoulder", "elbow", "wrist")


def _geom(model: mujoco.MjModel, name: str) -> int:
    return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)


def box_impedance(solimp: tuple[float, float, float]) -> Callable[[mujoco.MjModel], None]:
    """The box's ``solimp[:3]`` (dmin, dmax, width)."""
    def change(model: mujoco.MjModel) -> None:
        model.geom_solimp[_geom(model, OBJECT_GEOM), :3] = solimp
    return change


MUJOCO_SOLIMP = (0.9, 0.95, 0.001)
"""MuJoCo's default ``solimp[:3]``."""


def box_contact(time_constant: float) -> Callable[[mujoco.MjModel], None]:
    """The box's ``solref`` (its contacts with the floor and the palms: it has priority)."""
    def change(model: mujoco.MjModel) -> None:
        model.geom_solref[_geom(model, OBJECT_GEOM)] = (time_constant, 1.0)
    return change


def arm_damping(kv: float) -> Callable[[mujoco.MjModel], None]:
    """The arms' position servo damping [N m s/rad] (``biasprm[2] = -kv``)."""
    def change(model: mujoco.MjModel) -> None:
        for a in range(model.nu):
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or ""
            if any(j in name for j in ARM_JOINTS):
                model.actuator_biasprm[a, 2] = -kv
    return change


def arm_stiffness(kp: float) -> Callable[[mujoco.MjModel], None]:
    """The arms' position servo stiffness [N m/rad]."""
    def change(model: mujoco.MjModel) -> None:
        for a in range(model.nu):
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or ""
            if any(j in name for j in ARM_JOINTS):
                model.actuator_gainprm[a, 0], model.actuator_biasprm[a, 1] = kp, -kp
    return change


def _implicit_step(self: ArmImpedance, force: float, desired_force: float | None = None) -> float:
    p, dt = self.params, self.dt
    fd = p.desired_force if desired_force is None else desired_force
    v1 = (p.mass * (self.x - self.x_prev) / dt + dt * (fd - force)) / (p.mass + p.damping * dt)
    x_next = self.x + dt * v1
    if x_next >= self.upper or x_next <= self.lower:
        x_next = min(max(x_next, self.lower), self.upper)
        self.x_prev = x_next
    else:
        self.x_prev = self.x
    self.x = x_next
    return x_next


@contextmanager
def implicit_impedance() -> Any:
    """Eq (3) with the damping integrated implicitly, for the runs inside the block."""
    explicit = ArmImpedance.step
    ArmImpedance.step = _implicit_step  # type: ignore[method-assign]
    try:
        yield
    finally:
        ArmImpedance.step = explicit  # type: ignore[method-assign]


def measure(duration: float, changes: tuple[Callable[[mujoco.MjModel], None], ...] = ()) -> dict[str, float]:
    """One default push with the model ``changes``: the chatter figures and the box's sinking."""
    done: list[bool] = []

    def hook(t: float, data: mujoco.MjData) -> None:
        if not done:
            for change in changes:
                change(data.model)
            done.append(True)

    result = run_push(PushOptions(mass=5.0, duration=duration), hooks=(hook,))
    a = result.arrays
    figures = palm_force_chatter(a)
    assert figures is not None, "no steady push in the run"
    mean, rms = figures
    steady = steady_push(a)
    sink = 1e3 * (0.5 - float(np.mean(a["object_pose"][steady, 2])))
    palm = (a["left_palm_force"] + a["right_palm_force"])[steady, 0]
    return {"mean": mean, "rms": rms, "ratio": rms / mean, "min": float(palm.min()),
            "max": float(palm.max()), "sink_mm": sink}


DEFAULT = box_impedance(MUJOCO_SOLIMP)
VARIANTS: dict[str, tuple[tuple[Callable[[mujoco.MjModel], None], ...], bool]] = {
    "MuJoCo's default contact (solimp 0.9, 0.95, 1 mm; solref 0.02 s)": ((DEFAULT,), False),
    "default contact, arm servo kv 30 (10)": ((DEFAULT, arm_damping(30.0)), False),
    "default contact, arm servo kv 60": ((DEFAULT, arm_damping(60.0)), False),
    "default contact, arm servo kp 800 (400)": ((DEFAULT, arm_stiffness(800.0)), False),
    "default contact, eq (3) with implicit damping": ((DEFAULT,), True),
    "default contact, solref 0.05 s": ((DEFAULT, box_contact(0.05)), False),
    "default contact, solref 0.1 s": ((DEFAULT, box_contact(0.1)), False),
    "default contact, solref 0.2 s": ((DEFAULT, box_contact(0.2)), False),
    "solimp 0.1, 0.95, 2 mm": ((box_impedance((0.1, 0.95, 0.002)),), False),
    "solimp 0.3, 0.95, 1 mm (the box's, CONTACT_SOLIMP)": ((), False),
    "solimp 0.3, 0.95, 1 mm, arm servo kv 30": ((arm_damping(30.0),), False),
    "solimp 0.3, 0.95, 1 mm, eq (3) with implicit damping": ((), True),
}


def main() -> None:
    args = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    args.add_argument("--duration", type=float, default=4.0, help="simulated time per run [s]")
    duration = args.parse_args().duration
    print("| variant | mean [N] | RMS about the 50 ms mean [N] | ratio | min-max [N] | box sinks [mm] |")
    print("|---|---|---|---|---|---|")
    for label, (changes, implicit) in VARIANTS.items():
        if implicit:
            with implicit_impedance():
                r = measure(duration, changes)
        else:
            r = measure(duration, changes)
        print(f"| {label} | {r['mean']:.1f} | {r['rms']:.2f} | {r['ratio']:.3f} | "
              f"{r['min']:.0f}-{r['max']:.0f} | {r['sink_mm']:.2f} |", flush=True)


if __name__ == "__main__":
    main()
