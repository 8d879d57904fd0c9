"""The filter's QP: the tracking cost, the variable bounds, and the rows from the per-tick model.

:class:`TickData` is what one tick computed before the QP: its inputs, the motion limits and the
per-tick model's outputs (:mod:`.model`, which writes the constraint parts' rows G x <= h);
:class:`QPBuilder` adds the cost and the bounds and returns a :class:`~.qp_problem.QPProblem`
whose shapes depend only on (profile, N, K).

Cost (x = [U, speed slacks, comfort slack], U the B block commands, L_b the block lengths):

    sum_b L_b (u_b - u_nom)^T W (u_b - u_nom) + sum_{b>=1} (u_b - u_{b-1})^T S (u_b - u_{b-1})
      + sum (rho_slack * slack + w_q * slack^2)

The smoothness term does not tie u_0 to the executed command (ruckig shapes the output), so with
no constraint active the solution is u_0 = u_nom exactly (minimal invasiveness).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from .config import RobotProfile, Weights
from .constraints import Layout, MotionLimits, fill_bounds
from .constraints.limits import static_bounds
from .model import ModelOutputs
from .proxemics.params import ProxemicParams
from .qp_problem import QPProblem


@dataclass(frozen=True)
class TickData:
    """One tick before its QP (world frame unless stated; K person slots).

    Attributes:
        profile, params: the robot profile and the proxemic settings. dt: control period [s].
        state: (x, y, yaw) of the robot [m, m, rad].
        command: (nu,) the command being executed (the last shaped output), body frame.
        accel: (nu,) its rate of change [m/s^2, rad/s^2].
        nominal: (nu,) the nominal command, body frame.
        linearization: (B, nu) the block commands the model is linearised around.
        motion: what the tick assumes of the command sent now.
        model: the per-tick model's outputs (the QP's rows among them).
        chosen: indices into the tick's people of the slots (slot i holds ``chosen[i]``).
    """

    profile: RobotProfile
    params: ProxemicParams
    dt: float
    state: NDArray[np.float64]
    command: NDArray[np.float64]
    accel: NDArray[np.float64]
    nominal: NDArray[np.float64]
    linearization: NDArray[np.float64]
    motion: MotionLimits
    model: ModelOutputs
    chosen: tuple[int, ...]


class QPBuilder:
    """Fixed-shape QP for one (profile, N, K): P is constant, the rest is rewritten each tick.

    ``hard_rows`` (m,) and ``pattern`` (m, n) come from the per-tick model (its parts)."""

    def __init__(
        self,
        profile: RobotProfile,
        weights: Weights,
        layout: Layout,
        hard_rows: NDArray[np.bool_],
        pattern: NDArray[np.bool_],
    ) -> None:
        self.profile = profile
        self.weights = weights
        self.layout = layout
        self.hard_rows = hard_rows
        self.pattern = pattern
        self.P, track = self._hessian()
        self._bounds = static_bounds(self.layout, profile)
        self._boxed: dict[bytes, tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
        # q = [-2 L_b W u_nom per block, slack penalties]: the tick only rewrites the first part
        self._q = np.zeros(self.layout.n)
        self._q[self.layout.speed_slack] = weights.speed_cap
        self._q[self.layout.comfort_slack] = weights.comfort
        self._track_gradient = -2.0 * track  # (B*nu,) times the nominal command's axes
        self._column_axis = np.tile(np.arange(profile.nu), self.layout.n_blocks)

    def _hessian(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        lay, w = self.layout, self.weights
        per_axis_track = (
            [w.track_speed, w.track_turn]
            if lay.nu == 2
            else [w.track_speed, w.track_lateral, w.track_turn]
        )
        per_axis_smooth = (
            [w.smooth_speed, w.smooth_turn]
            if lay.nu == 2
            else [w.smooth_speed, w.smooth_speed, w.smooth_turn]
        )
        lengths = np.repeat(np.asarray(lay.blocks, dtype=float), lay.nu)
        track = np.tile(per_axis_track, lay.n_blocks) * lengths
        n_cmd = lay.n_commands
        P = np.zeros((lay.n, lay.n))
        P[:n_cmd, :n_cmd] = 2.0 * np.diag(track)
        smooth = np.diag(per_axis_smooth)
        for k in range(1, lay.n_blocks):
            a, b = lay.command(k - 1), lay.command(k)
            P[a, a] += 2 * smooth
            P[b, b] += 2 * smooth
            P[a, b] -= 2 * smooth
            P[b, a] -= 2 * smooth
        P[n_cmd:, n_cmd:] = 2.0 * w.slack_quadratic * np.eye(lay.n - n_cmd)
        return P, track

    def _boxed_bounds(
        self, command_box: tuple[NDArray[np.float64], NDArray[np.float64]] | None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The static bounds intersected with a per-axis command box for every block, computed
        once per box (a filter uses two: forward and reverse)."""
        if command_box is None:
            return self._bounds
        key = command_box[0].tobytes() + command_box[1].tobytes()
        bounds = self._boxed.get(key)
        if bounds is None:
            lb, ub = (array.copy() for array in self._bounds)
            fill_bounds(self.layout, None, lb, ub, command_box)
            bounds = self._boxed[key] = (lb, ub)
        return bounds

    def build(
        self,
        data: TickData,
        command_box: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
    ) -> QPProblem:
        """This tick's QP (fresh arrays except P, which is shared and must not be modified);
        ``command_box``: per-axis (low, high) (nu,) every block command must also respect."""
        lay = self.layout
        q = self._q.copy()
        np.multiply(self._track_gradient, data.nominal[self._column_axis], out=q[: lay.n_commands])
        low, high = self._boxed_bounds(command_box)
        lb, ub = low.copy(), high.copy()
        fill_bounds(lay, data.motion, lb, ub)
        model = data.model
        return QPProblem(
            self.P,
            q,
            model.G,
            model.h,
            lb,
            ub,
            hard_rows=self.hard_rows,
            pattern=self.pattern,
            meta={},
        )


__all__ = ["QPBuilder", "TickData"]
