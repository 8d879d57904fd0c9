"""The smoother's float fast path gives the array implementation's results bit for bit.

Two references:

- tests/data/smoothing_replay.npz, recorded from main before the fast path
  (tests/data/record_smoothing_replay.py): the filter's own smoother calls in closed loops
  (0 and 20 people, both robots) and seeded random sequences (limits, signed zeros, huge and
  non-finite values, commits of arbitrary arrays, resets beyond the range);
- :class:`ReferenceSmoother` below, that implementation verbatim, run side by side with the
  current one on further random sequences, also with ruckig failing in each way it can (raising,
  returning an error, non-finite output), so the fallback arithmetic is compared too.

Equal means: the same float64 values (NaN where NaN), the same signs of zero, the same flags,
the same exception type.
"""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from ruckig import (
    ControlInterface,
    InputParameter,
    OutputParameter,
    Result,
    Ruckig,
    Synchronization,
)

from safety_filter.config import RobotProfile
from safety_filter.smoothing import CommandSmoother, Proposal

DATA = Path(__file__).resolve().parent / "data"


def _load_recorder():
    path = DATA / "record_smoothing_replay.py"
    spec = importlib.util.spec_from_file_location("record_smoothing_replay", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


recorder = _load_recorder()
RESET_REST, RESET, PROPOSE, STOP, COMMIT, COMMIT_ARRAYS = range(6)
DT = recorder.DT


def same(a, b) -> bool:
    """Bit-identical float arrays (NaN equal to NaN, -0.0 distinct from 0.0)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return (
        a.shape == b.shape
        and np.array_equal(a, b, equal_nan=True)
        and np.array_equal(np.signbit(a), np.signbit(b))
    )


# --- the fixture recorded from the old implementation -----------------------------------------
@pytest.fixture(scope="module")
def recorded():
    return np.load(DATA / "smoothing_replay.npz")


@pytest.mark.parametrize("robot", ["scout_mini", "go1"])
@pytest.mark.parametrize("sequence", ["loop0", "loop20", "random"])
def test_recorded_sequences_replay_bit_for_bit(recorded, robot, sequence):
    key = f"{robot}/{sequence}"
    kinds, values, index = (recorded[f"{key}/{name}"] for name in ("kind", "value", "index"))
    velocity, acceleration = recorded[f"{key}/velocity"], recorded[f"{key}/acceleration"]
    flags, raised, resets = (
        recorded[f"{key}/flags"],
        recorded[f"{key}/raised"],
        recorded[f"{key}/reset"],
    )
    profile = RobotProfile.preset(robot)
    smoother = CommandSmoother(profile, DT)
    made: list[Proposal | None] = []
    reset_count = 0
    for kind, row, k in zip(kinds, values, index, strict=True):
        if kind in (RESET_REST, RESET):
            got = smoother.reset() if kind == RESET_REST else smoother.reset(row[0].copy())
            assert same(got, resets[reset_count])
            reset_count += 1
        elif kind in (PROPOSE, STOP):
            n = len(made)
            if raised[n]:
                with pytest.raises(Exception) as info:
                    smoother.propose(row[0].copy()) if kind == PROPOSE else smoother.propose_stop()
                assert type(info.value).__name__ == raised[n]
                made.append(None)
                continue
            proposal = (
                smoother.propose(row[0].copy()) if kind == PROPOSE else smoother.propose_stop()
            )
            assert same(proposal.velocity, velocity[n]), (key, n)
            assert same(proposal.acceleration, acceleration[n]), (key, n)
            assert (proposal.ok, proposal.strong, proposal.cut) == tuple(flags[n]), (key, n)
            made.append(proposal)
        elif kind == COMMIT:
            if made[k] is not None:
                smoother.commit(made[k])
        else:
            smoother.commit(Proposal(row[0].copy(), row[1].copy(), ok=False, strong=True))
    assert len(made) == len(flags) and reset_count == len(resets)


def test_the_recorded_loops_run_the_fast_path(recorded, monkeypatch):
    """The closed-loop sequences never need the arrays (else the replay proves little)."""
    for robot in ("scout_mini", "go1"):
        smoother = CommandSmoother(RobotProfile.preset(robot), DT)

        def arrays(*_args, **_kwargs):
            raise AssertionError("array path taken")

        monkeypatch.setattr(smoother, "_step", arrays)
        key = f"{robot}/loop20"
        made = []
        for kind, row, k in zip(
            recorded[f"{key}/kind"], recorded[f"{key}/value"], recorded[f"{key}/index"], strict=True
        ):
            if kind == RESET:
                smoother.reset(row[0].copy())
            elif kind == PROPOSE:
                made.append(smoother.propose(row[0].copy()))
            elif kind == STOP:
                made.append(smoother.propose_stop())
            elif kind == COMMIT:
                smoother.commit(made[k])


# --- side by side with the old implementation -------------------------------------------------
def _clip(value, low, high):
    return np.minimum(np.maximum(value, low), high)


def _direction_box(velocity, target, lower, upper, *, stop=False):
    if stop:
        return np.minimum(velocity, 0.0), np.maximum(velocity, 0.0)
    low = np.where((target < 0.0) | (velocity < 0.0), lower, 0.0)
    high = np.where((target > 0.0) | (velocity > 0.0), upper, 0.0)
    return low, high


def _feasible_acceleration(velocity, acceleration, low, high, accel_limit, jerk_limit):
    up = np.sqrt(2.0 * jerk_limit * np.maximum(high - velocity, 0.0))
    down = np.sqrt(2.0 * jerk_limit * np.maximum(velocity - low, 0.0))
    return _clip(acceleration, -np.minimum(down, accel_limit), np.minimum(up, accel_limit))


class ReferenceSmoother:
    """safety_filter.smoothing.CommandSmoother at main f59128a, verbatim (arrays only)."""

    def __init__(self, profile: RobotProfile, dt: float) -> None:
        self.profile = profile
        self.dt = dt
        nu = profile.nu
        self._otg = Ruckig(nu, dt)
        self._normal = self._input(profile.max_acceleration, profile.max_jerk, emergency=False)
        self._emergency = self._input(
            profile.emergency_deceleration, profile.emergency_jerk, emergency=True
        )
        self._out = OutputParameter(nu)
        self._limits = {
            False: (np.asarray(profile.max_acceleration, float), np.asarray(profile.max_jerk)),
            True: (
                np.asarray(profile.emergency_deceleration, float),
                np.asarray(profile.emergency_jerk, float),
            ),
        }
        self.lower = np.asarray(profile.min_velocity, dtype=float)
        self.upper = np.asarray(profile.max_velocity, dtype=float)
        self.velocity = np.zeros(nu)
        self.acceleration = np.zeros(nu)

    def _input(self, accel, jerk, *, emergency: bool) -> InputParameter:
        nu = self.profile.nu
        inp = InputParameter(nu)
        inp.control_interface = ControlInterface.Velocity
        inp.current_position = [0.0] * nu
        inp.max_acceleration = list(accel)
        inp.max_jerk = list(jerk)
        inp.target_acceleration = [0.0] * nu
        if emergency:
            trans = len(self.profile.translational_axes)
            inp.per_dof_synchronization = [Synchronization.Phase] * trans + [Synchronization.No]
        else:
            inp.synchronization = Synchronization.No
        return inp

    def reset(self, velocity=None) -> float:
        self.acceleration = np.zeros(self.profile.nu)
        if velocity is None:
            self.velocity = np.zeros(self.profile.nu)
            return 0.0
        velocity = np.asarray(velocity, dtype=float)
        self.velocity = np.clip(velocity, self.lower, self.upper)
        return float(np.abs(velocity - self.velocity).max())

    def propose(self, target) -> Proposal:
        target = _clip(np.asarray(target, dtype=float), self.lower, self.upper)
        return self._step(target, emergency=False)

    def propose_stop(self) -> Proposal:
        return self._step(np.zeros(self.profile.nu), emergency=True)

    def commit(self, proposal: Proposal) -> None:
        self.velocity = proposal.velocity.copy()
        self.acceleration = proposal.acceleration.copy()

    def _step(self, target, *, emergency: bool) -> Proposal:
        accel_limit, jerk_limit = self._limits[emergency]
        low, high = _direction_box(self.velocity, target, self.lower, self.upper, stop=emergency)
        limited = _clip(self.acceleration, -accel_limit, accel_limit)
        start = _feasible_acceleration(self.velocity, limited, low, high, accel_limit, jerk_limit)
        inp = self._emergency if emergency else self._normal
        inp.current_velocity = self.velocity.tolist()
        inp.current_acceleration = start.tolist()
        inp.target_velocity = target.tolist()
        try:
            ok = self._otg.update(inp, self._out) in (Result.Working, Result.Finished)
        except (ValueError, RuntimeError):
            ok = False
        if ok:
            velocity = np.array(self._out.new_velocity)
            acceleration = np.array(self._out.new_acceleration)
            ok = bool(np.isfinite(velocity).all() and np.isfinite(acceleration).all())
        if not ok:
            move = np.clip(target - self.velocity, -accel_limit * self.dt, accel_limit * self.dt)
            velocity, acceleration = self.velocity + move, move / self.dt
        inside = _clip(velocity, low, high)
        cut = bool((start != limited).any() or (inside != velocity).any())
        acceleration = np.where(inside == velocity, acceleration, 0.0)
        return Proposal(inside, acceleration, ok, strong=emergency, cut=cut)


class _Output:
    """A stand-in OutputParameter (ruckig's outputs cannot be written from Python)."""

    def __init__(self, nu: int) -> None:
        self.new_velocity = [0.0] * nu
        self.new_acceleration = [0.0] * nu


class _Failing:
    """ruckig failing on every ``period``-th call in one way: "raise" (ValueError), "error"
    (an error Result), "nan" (a non-finite output); the other calls are ruckig's."""

    def __init__(self, nu: int, dt: float, how: str, period: int) -> None:
        self.real, self.real_out = Ruckig(nu, dt), OutputParameter(nu)
        self.how, self.period, self.calls = how, period, 0

    def update(self, inp, out):
        self.calls += 1
        result = self.real.update(inp, self.real_out)
        out.new_velocity = list(self.real_out.new_velocity)
        out.new_acceleration = list(self.real_out.new_acceleration)
        if self.calls % self.period:
            return result
        if self.how == "raise":
            raise ValueError("-101 is not a valid Result")
        if self.how == "error":
            return Result.Error
        out.new_velocity[0] = math.nan if self.calls % 2 else math.inf
        return result


def _side_by_side(profile: RobotProfile, ops, smoothers) -> int:
    """Run ``ops`` through both smoothers, asserting the same outcome at every call."""
    new, old = smoothers
    made: list[tuple[Proposal, Proposal] | None] = []
    compared = 0
    for kind, value in ops:
        if kind in (RESET_REST, RESET):
            args = () if kind == RESET_REST else (value,)
            assert same(new.reset(*args), old.reset(*args))
        elif kind in (PROPOSE, STOP):
            outcomes = []
            for smoother in (new, old):
                try:
                    if kind == PROPOSE:
                        outcomes.append(smoother.propose(np.array(value, float)))
                    else:
                        outcomes.append(smoother.propose_stop())
                except Exception as err:
                    outcomes.append(type(err).__name__)
            a, b = outcomes
            if isinstance(b, str):
                assert a == b
                made.append(None)
                continue
            assert isinstance(a, Proposal), a
            assert same(a.velocity, b.velocity), (a, b)
            assert same(a.acceleration, b.acceleration), (a, b)
            assert (a.ok, a.strong, a.cut) == (b.ok, b.strong, b.cut), (a, b)
            made.append((a, b))
            compared += 1
        elif kind == COMMIT:
            if made[value] is not None:
                new.commit(made[value][0])
                old.commit(made[value][1])
        else:
            for smoother in (new, old):
                smoother.commit(Proposal(value[0].copy(), value[1].copy(), ok=False, strong=True))
        assert same(new.velocity, old.velocity) and same(new.acceleration, old.acceleration)
    return compared


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # the non-finite ops, in numpy
@pytest.mark.parametrize("robot", ["scout_mini", "go1"])
@pytest.mark.parametrize("failure", [None, "raise", "error", "nan"])
def test_random_sequences_match_the_old_implementation(robot, failure):
    profile = RobotProfile.preset(robot)
    seed = (
        100
        + 10 * ["scout_mini", "go1"].index(robot)
        + [None, "raise", "error", "nan"].index(failure)
    )
    ops = recorder.random_ops(profile, 1500, seed=seed)
    pair = (CommandSmoother(profile, DT), ReferenceSmoother(profile, DT))
    if failure is not None:
        for smoother in pair:
            smoother._otg = _Failing(profile.nu, DT, failure, period=3)
            smoother._out = _Output(profile.nu)
    assert _side_by_side(profile, ops, pair) > 1000


@pytest.mark.parametrize("robot", ["scout_mini", "go1"])
def test_ties_and_signed_zeros_match_the_old_implementation(robot):
    """Every combination of the executed velocity and acceleration exactly on a bound, zero of
    either sign, and the target likewise: ``np.maximum``/``np.minimum`` ties and zero signs."""
    profile = RobotProfile.preset(robot)
    nu = profile.nu
    lower, upper = profile.min_velocity, profile.max_velocity
    accel = profile.max_acceleration
    ops: list[tuple] = []
    rng = np.random.default_rng(5)
    for _ in range(600):
        pick = rng.integers(6, size=(3, nu))
        velocity = np.array(
            [(0.0, -0.0, lower[i], upper[i], 1e-300, -0.3)[pick[0, i]] for i in range(nu)]
        )
        current = np.array(
            [(0.0, -0.0, accel[i], -accel[i], 2 * accel[i], 0.1)[pick[1, i]] for i in range(nu)]
        )
        target = np.array(
            [(0.0, -0.0, lower[i], upper[i], -1e-300, 0.2)[pick[2, i]] for i in range(nu)]
        )
        ops.append((COMMIT_ARRAYS, np.stack([velocity, current])))
        ops.append((PROPOSE, target) if rng.random() < 0.7 else (STOP, None))
    pair = (CommandSmoother(profile, DT), ReferenceSmoother(profile, DT))
    assert _side_by_side(profile, ops, pair) == 600


def test_numpy_ties_are_what_the_float_path_assumes():
    """The float path writes ``np.maximum(a, b)`` as ``a if a > b else b`` and ``np.minimum``
    as ``a if a < b else b`` (a tie gives the second operand: its sign of zero; numpy 1.24 to
    2.x alike). Should numpy change that, this fails first. (``np.clip`` is not assumed: it
    kept the bound's sign of zero on a tie before numpy 2.1, the value's since.)"""
    zeros = (0.0, -0.0)
    for a in zeros:
        for b in zeros:
            for n in (2, 3):
                array = np.full(n, a)
                assert same(np.maximum(array, b), np.full(n, a if a > b else b))
                assert same(np.minimum(array, b), np.full(n, a if a < b else b))
                assert same(np.maximum(array, np.full(n, b)), np.full(n, a if a > b else b))
                assert same(np.minimum(array, np.full(n, b)), np.full(n, a if a < b else b))


@pytest.mark.parametrize("dtype", [np.float32, np.longdouble, ">f8", np.int64, object])
def test_other_dtypes_match_the_old_implementation(dtype):
    """Executed commands and targets of other dtypes (committed from outside, or passed as the
    target) give the old results: the float path takes only float64 (or lists of floats)."""
    profile = RobotProfile.preset("go1")
    rng = np.random.default_rng(9)
    new, old = CommandSmoother(profile, DT), ReferenceSmoother(profile, DT)
    for _ in range(200):
        velocity = rng.uniform(profile.min_velocity, profile.max_velocity)
        accel = rng.uniform(-1.0, 1.0, profile.nu)
        target = rng.uniform(profile.min_velocity, profile.max_velocity)
        if dtype is np.int64:
            velocity, accel, target = np.round(velocity), np.round(accel), np.round(target)
        velocity, accel = velocity.astype(dtype), accel.astype(dtype)
        for smoother in (new, old):
            smoother.commit(Proposal(velocity.copy(), accel.copy()))
        stop = rng.random() < 0.3
        for given in (target.astype(dtype), list(target), tuple(target.astype(dtype))):
            outcomes = []
            for smoother in (new, old):
                try:
                    outcomes.append(smoother.propose_stop() if stop else smoother.propose(given))
                except Exception as err:  # (object arrays: numpy's sqrt refuses them)
                    outcomes.append(type(err).__name__)
            a, b = outcomes
            if isinstance(b, str):
                assert a == b
                continue
            assert same(a.velocity, b.velocity) and same(a.acceleration, b.acceleration)
            assert (a.ok, a.strong, a.cut) == (b.ok, b.strong, b.cut)
