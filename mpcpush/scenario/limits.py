"""Every range and size limit of mpcpush's inputs, in one place (README "Scenario format").

The ranges keep a scenario within what a humanoid's linear inverted pendulum can mean; the sizes
bound the memory and the time of every plan and every simulated run, and both are checked
before any work starts. :data:`LIMITS` is the instance everything uses; each field documents
its unit and why it has that value.
"""

from __future__ import annotations

from dataclasses import dataclass

from mpcpush.input_files import MAX_TEXT_BYTES


@dataclass(frozen=True)
class Limits:
    """The limits (SI units). Ranges are ``(low, high)``, both included."""

    # --- physical ranges of a scenario ------------------------------------------------------
    com_height: tuple[float, float] = (0.1, 3.0)
    """COG height above the ZMP plane [m]: a 10 cm toy biped to a 3 m giant."""
    gravity: tuple[float, float] = (1.0, 30.0)
    """[m/s^2]: the Moon (1.62) to beyond Jupiter (24.8); with ``com_height`` this keeps
    ``omega = sqrt(g / z)`` in 0.58..17 1/s, where the plans stay well conditioned."""
    position: float = 1e3
    """Bound on ``|x|`` and ``|y|`` of every point (COG, ZMP, feet, footsteps) [m]: a 2 km
    floor, and rounding errors of at most 1e3 * 2.2e-16 m."""
    speed: float = 10.0
    """Bound on ``|vx|`` and ``|vy|`` of the initial COG and ZMP velocities and of the
    disturbance kicks [m/s]: beyond a human sprint, within what the pendulum can be asked."""
    reach: float = 3.0
    """Largest distance [m] between the two feet (at t = 0 and after every landing) and from
    the feet's midpoint to the initial COG and ZMP: a leg span no biped of ``com_height`` <= 3 m
    exceeds."""
    foot_size: tuple[float, float] = (0.02, 1.0)
    """Sole length and width [m]."""
    dt: tuple[float, float] = (1e-3, 0.1)
    """Planner sampling and control period [s]: 1 kHz, the usual humanoid control rate (a finer
    grid adds samples, not accuracy of the model), to 10 Hz."""
    samples_per_section: int = 4
    """Every section (single or double support, start, stops) lasts at least this many ``dt``
    (so ``dt`` <= shortest section / 4): a cubic ZMP section sampled fewer times is not
    represented by the plan, and a receding-horizon planner cannot follow it."""

    # --- sizes of a plan ---------------------------------------------------------------------
    max_duration: float = 600.0
    """Longest plan [s] (ten minutes of walking, about 700 steps of 0.8 s)."""
    max_samples: int = 100_000
    """Most samples of a plan, ``duration / dt + 1`` (about 10 MB of arrays)."""
    max_planned_samples: int = 1_000_000
    """Most samples planned in total: the first plan plus, for each replan and disturbance, the
    samples from it to the end (every planner's work is linear in them)."""
    max_footsteps: int = 200
    """Most footsteps of a list (the scenario's, and each replan's); a plan has at most
    ``2 max_footsteps + 3`` sections."""
    max_replans: int = 20
    """Most replans of a scenario."""
    max_disturbances: int = 20
    """Most disturbances of a scenario."""
    max_file_bytes: int = MAX_TEXT_BYTES
    """Largest scenario file [bytes] (the bundled ones are under 2 kB): the size of every text
    input (:data:`mpcpush.input_files.MAX_TEXT_BYTES`)."""
    max_json_depth: int = 32
    """Deepest nesting of objects and lists in a scenario (the contract needs 4)."""

    # --- planner options ---------------------------------------------------------------------
    max_horizon: float = 10.0
    """Longest preview or prediction horizon [s] (the pendulum forgets in 1/omega < 2 s)."""
    max_preview_periods: int = 1_000
    """Most preview periods ``horizon / dt`` of ``preview`` and ``preview-qp`` (default 320)."""
    max_mpc_periods: int = 100
    """Most prediction periods ``horizon / period`` of ``lmpc`` and ``nmpc`` (default 16)."""
    max_points_per_period: int = 10
    """Most ZMP constraint points per MPC period."""
    max_mpc_points: int = 1_000_000
    """Most ZMP constraint points over a whole MPC plan (MPC steps x points per step), each about
    0.5 kB of box vectors while solving."""
    weight: tuple[float, float] = (1e-12, 1e12)
    """Range of a nonzero cost weight; two weights 1e24 apart are beyond double precision."""
    max_first_section: float = 1.0
    """Largest ``min_first_section`` of the analytic planner [s] (default 0.05)."""

    # --- simulation jobs (walk, push) ----------------------------------------------------------
    sim_duration: tuple[float, float] = (0.5, 300.0)
    """Simulated time of a push or walk run [s]: at least one double support of the gait; at
    most five minutes (about 30 MB of log at 500 Hz, a minute or two of wall time)."""
    max_walk_steps: int = 100
    """Most steps of a generated walk (``walk --steps``): about 80 s of simulated walking."""
    max_sweep_runs: int = 5_000
    """Most runs of a sweep (a grid's product of axis lengths, or ``samples``), checked before
    the runs are expanded: every run is validated before the first starts, 0.3-0.7 ms each on
    the 2-core reference machine (10 000 runs took 8.2 s at load 3 before the first run, 5 000
    stay within 5 s), and 5 000 pushes of 12 s are about a day on two cores."""
    object_mass: float = 1000.0
    """Heaviest pushed object [kg] (a small car): far beyond what any humanoid moves (the
    bundled robots stop at about 30 kg), where MuJoCo's hand contacts still solve."""
    friction: float = 5.0
    """Largest object-floor friction coefficient [-] (rubber on dry concrete is about 1)."""
    max_force: float = 5000.0
    """Largest external force of a disturbance, hold or pelvis push [N]: about five times the
    weight of a 100 kg robot."""
    control_dt: tuple[float, float] = (5e-4, 0.01)
    """Whole-body control period [s]: 2 kHz (the IK dominates the cost of a step) to 100 Hz
    (slower, the stabiliser cannot act within a 0.1 s double support)."""

    @property
    def planner_dt(self) -> tuple[float, float]:
        """Planner period of a walk (``walk --dt``) [s]: a scenario's ``dt`` range."""
        return self.dt


LIMITS = Limits()
"""The limits in force."""


def control_rates(step: float) -> list[float]:
    """The control rates a run can have with the MuJoCo time step ``step`` [s], fastest first
    [Hz]: the MuJoCo rate divided by each whole number of steps per control step whose period
    is within ``LIMITS.control_dt`` (500, 250, 166.667, 125, 100 Hz with the 2 ms step)."""
    lo, hi = LIMITS.control_dt
    return [1.0 / (k * step) for k in range(1, int(hi / step + 1e-9) + 1) if k * step >= lo]
