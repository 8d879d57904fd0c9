"""Kinematic models of the two platforms and their linearisation along the horizon (casadi).

State (x, y, yaw) in the world frame [m, m, rad]; commands in the body frame, held for one
control period dt [s]:

- unicycle (Scout Mini): u = (v, w) [m/s, rad/s];
- holonomic with yaw (Go1): u = (vx, vy, w) [m/s, m/s, rad/s].

Each step integrates the body velocity rotated by the mid-step heading,
``p+ = p + dt R(yaw + w dt / 2) (vx, vy)``, ``yaw+ = yaw + w dt`` (exact for w = 0, second-order
accurate otherwise). The plan holds each command over a block of steps (``blocks``, lengths in
steps; all ones = one command per step). The model is written once in casadi; casadi
differentiates it, so the Jacobian of the predicted positions with respect to the stacked block
commands is exact for the model.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from .config import Kinematics


@dataclass(frozen=True)
class Rollout:
    """Predicted motion for a stacked command sequence (N steps, nu axes).

    Attributes:
        positions: (N, 2) positions after steps 1..N [m].
        yaws: (N,) headings after steps 1..N [rad].
        jacobian: (N, 2, B*nu) d positions / d stacked block commands [s].
    """

    positions: NDArray[np.float64]
    yaws: NDArray[np.float64]
    jacobian: NDArray[np.float64]


def discrete_step(kinematics: Kinematics, state, u, dt: float):
    """One control period of the model (casadi symbols in, symbols out): state (x, y, yaw),
    command u (nu,), period dt [s]."""
    yaw = state[2]
    if kinematics == "unicycle":
        vx, vy, w = u[0], 0.0, u[1]
    else:
        vx, vy, w = u[0], u[1], u[2]
    mid = yaw + w * dt / 2
    c, s = ca.cos(mid), ca.sin(mid)
    return ca.vertcat(
        state[0] + dt * (c * vx - s * vy), state[1] + dt * (s * vx + c * vy), yaw + dt * w
    )


@lru_cache(maxsize=16)
def rollout_function(kinematics: Kinematics, blocks: tuple[int, ...], dt: float) -> ca.Function:
    """casadi Function ``(x0 (3,), U (B*nu,)) -> (positions (2, N), yaws (1, N), J (2N, B*nu))``.

    Built once per (kinematics, blocks, dt) and cached. Row 2k / 2k+1 of J is x / y after step
    k+1; N = sum(blocks).
    """
    nu = 2 if kinematics == "unicycle" else 3
    horizon = sum(blocks)
    x0 = ca.MX.sym("x0", 3)
    stacked = ca.MX.sym("U", len(blocks) * nu)
    state = x0
    positions, yaws = [], []
    for b, length in enumerate(blocks):
        for _ in range(length):
            state = discrete_step(kinematics, state, stacked[b * nu : (b + 1) * nu], dt)
            positions.append(state[:2])
            yaws.append(state[2])
    flat = ca.vertcat(*positions)
    jac = ca.densify(ca.jacobian(flat, stacked))
    fun = ca.Function(
        f"rollout_{kinematics}_{horizon}",
        [x0, stacked],
        [ca.reshape(flat, 2, horizon), ca.horzcat(*yaws), jac],
        ["x0", "U"],
        ["positions", "yaws", "J"],
    )
    # Expand to an SX graph: much faster to evaluate for these small scalar expressions.
    return fun.expand()


class KinematicModel:
    """A platform's kinematics over a fixed horizon; :meth:`rollout` evaluates the casadi model.

    Evaluation goes through casadi's FunctionBuffer (no conversion of casadi matrices on the hot
    path): inputs are copied into fixed numpy buffers and casadi writes the outputs in place.
    """

    def __init__(self, kinematics: Kinematics, blocks: tuple[int, ...], dt: float) -> None:
        self.kinematics = kinematics
        self.blocks = tuple(int(b) for b in blocks)
        self.horizon = sum(self.blocks)
        self.dt = dt
        self.nu = 2 if kinematics == "unicycle" else 3
        self.function = rollout_function(kinematics, self.blocks, float(dt))
        n, nvar = self.horizon, len(self.blocks) * self.nu
        self._x0 = np.zeros(3)
        self._u = np.zeros(nvar)
        # casadi stores matrices column-major: a C-ordered (cols, rows) buffer is its transpose.
        self._positions = np.zeros((n, 2))
        self._yaws = np.zeros(n)
        self._jac_t = np.zeros((nvar, 2 * n))
        self._buffer, self._eval = self.function.buffer()
        array: NDArray[np.float64]
        # ignores: casadi's stub requires set_arg/set_res's size, numpy declares no Buffer for 3.10
        for i, array in enumerate((self._x0, self._u)):
            self._buffer.set_arg(i, memoryview(array))  # type: ignore[call-arg,arg-type]
        for i, array in enumerate((self._positions, self._yaws, self._jac_t)):
            self._buffer.set_res(i, memoryview(array))  # type: ignore[call-arg,arg-type]

    def rollout(self, state: NDArray[np.float64], commands: NDArray[np.float64]) -> Rollout:
        """Positions, yaws and Jacobian for block ``commands`` (B, nu) from ``state`` (x, y, yaw).

        The returned arrays are fresh copies (safe to keep).
        """
        self._x0[:] = state
        self._u[:] = commands.reshape(-1)
        self._eval()
        n = self.horizon
        jacobian = self._jac_t.T.reshape(n, 2, len(self.blocks) * self.nu)
        return Rollout(self._positions.copy(), self._yaws.copy(), jacobian)


__all__ = ["KinematicModel", "Rollout", "discrete_step", "rollout_function"]
