"""Your own planner: a small MPC, registered, then cross-validated against the analytic one.

``SmallMPC`` is unconstrained linear MPC on the cart-table model (Wieber 2006 without the
support constraints): every ``dt`` it minimises, over the jerks ``U`` of the next ``N`` periods,
``sum_i (zmp_i - zmp_ref_i)^2 + r u_i^2`` with ``zmp = Zx x0 + Zu U`` (eq 6 of the paper as
``zmp = c - c''/omega^2``), and applies the first jerk. Unconstrained, the first jerk is a linear
law ``u = -Kx x0 + Kr zmp_ref[1..N]`` whose gains are computed once per ``(omega, dt)``: that is
the build; the solve runs the law over the plan. The hand force of eq (1) enters through the
problem's virtual ZMP reference. Run ``python examples/planning/own_planner.py``.
"""

from __future__ import annotations

import numpy as np

import mpcpush
from mpcpush.api import JerkTrajectory, PlanningProblem, cart_table, checks, compare, format_checks


class SmallMPC(mpcpush.Planner):
    """Unconstrained linear MPC of the ZMP, jerk input, 1.6 s horizon (an example planner)."""

    name = "small-mpc"
    description = "unconstrained linear MPC of the ZMP (examples/planning/own_planner.py)"

    def __init__(self, horizon: float = 1.6, jerk_weight: float = 1e-6) -> None:
        super().__init__()
        self.horizon, self.jerk_weight = horizon, jerk_weight  # [s], [s^6/m^2 per 1/m^2]

    def build_key(self, problem: PlanningProblem) -> tuple:
        return (problem.omega, problem.dt)

    def build(self, problem: PlanningProblem) -> tuple[np.ndarray, np.ndarray]:
        dt, n = problem.dt, max(1, round(self.horizon / problem.dt))
        A, B = cart_table(dt)
        C = np.array([1.0, 0.0, -1.0 / problem.omega**2])  # zmp = C x (eq 6)
        powers = [np.eye(3)]
        for _ in range(n):
            powers.append(A @ powers[-1])
        Zx = np.array([C @ powers[i + 1] for i in range(n)])  # (n, 3): zmp_i from x0
        h = np.array([C @ powers[k] @ B for k in range(n)])  # zmp_i from u_j: h[i - j], j <= i
        lag = np.subtract.outer(np.arange(n), np.arange(n))
        Zu = np.where(lag >= 0, h[np.maximum(lag, 0)], 0.0)  # (n, n), lower triangular Toeplitz
        gain = np.linalg.solve(Zu.T @ Zu + self.jerk_weight * np.eye(n), Zu.T)[0]  # first jerk
        return gain @ Zx, gain  # u = gain @ (ref - Zx x0)

    def solve(self, problem: PlanningProblem, built: tuple[np.ndarray, np.ndarray]) -> JerkTrajectory:
        kx, kr = built
        dt, w, s = problem.dt, problem.omega, problem.initial
        steps = round((problem.tf - problem.t0) / dt)
        grid = problem.t0 + dt * np.arange(steps + 1)
        ref = problem.virtual_zmp_reference()
        t_ref = np.minimum(problem.t0 + dt * np.arange(1, steps + len(kr) + 1), problem.tf)
        zmp_ref = ref(t_ref)  # (steps + N, 2), held after tf
        A, B = cart_table(dt)
        x = np.stack([s.com, s.com_vel, w**2 * (s.com - s.zmp)])  # (3, 2): c, c', c''
        states, jerks = [x], []
        for k in range(steps):
            u = kr @ zmp_ref[k:k + len(kr)] - kx @ x
            x = A @ x + np.outer(B, u)
            states.append(x)
            jerks.append(u)
        return JerkTrajectory(w, grid, np.array(states), np.array(jerks))


def main() -> None:
    mpcpush.register_planner("small-mpc", SmallMPC)
    rows = compare("three_steps", ["analytic", "small-mpc"])
    print(f"small-mpc: max |COG - analytic| {1e3 * max(rows[1].com_max_inner):.2f} mm "
          f"(inner), {rows[1].solve_ms_per_call:.1f} ms per plan")
    print(format_checks(checks(rows)))


if __name__ == "__main__":
    main()
