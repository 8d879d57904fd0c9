"""The tests' own oracle for the filter's safety claim: the model's formulas on the TRUE states.

Nothing here reads the filter's diagnostics (margins, required distances, braking bounds) or
calls its constraint code. The requirement is recomputed from the paper's Eq. 1 and the robot's
geometry, and the robot's stop from ruckig directly:

- Eq. 1: ``d_safety = v_rel * f_v * (t1 + t2) + max(r_p, r_bbox) + robot_size`` with v_rel the
  person's closing speed towards the robot (never negative), plus the part of the robot's
  footprint that reaches beyond ``robot_size`` towards the person (distances are measured from
  the robot's reference point, the footprint is a rectangle around it);
- the claim: if the robot started braking now (the command held for the reaction time t1, then
  ruckig's jerk-limited stop along its path at the robot's emergency braking limits, from the
  commanded speed and acceleration; optionally with the heading still turning at the commanded
  yaw rate until the yaw axis' own ruckig stop, the path integrated numerically), and the
  person kept closing in at their current closing speed during that time, the robot would
  still be outside that requirement when it stands.

The filter's own bound is more conservative (it allows for heading changes, bearing sweeps and
a closed-form upper bound of the stop): a correct filter satisfies this oracle on every tick it
does not flag as an emergency stop.
"""

from __future__ import annotations

import math

import numpy as np
from ruckig import ControlInterface, InputParameter, Result, Ruckig, Trajectory

#: Approach components below this [m/s] count as standing (numerical noise of the solvers).
STILL = 1e-6


def _stop_trajectory(speed: float, accel: float, decel: float, jerk: float) -> Trajectory:
    inp = InputParameter(1)
    inp.control_interface = ControlInterface.Velocity
    inp.current_position = [0.0]
    inp.current_velocity = [float(speed)]
    inp.current_acceleration = [float(min(max(accel, -decel), decel))]
    inp.target_velocity = [0.0]
    inp.target_acceleration = [0.0]
    inp.max_acceleration = [decel]
    inp.max_jerk = [jerk]
    trajectory = Trajectory(1)
    result = Ruckig(1).calculate(inp, trajectory)
    assert result in (Result.Working, Result.Finished), result
    return trajectory


def ruckig_stop(speed: float, accel: float, decel: float, jerk: float) -> tuple[float, float]:
    """(distance [m], duration [s]) of ruckig's time-optimal stop from ``speed``, ``accel``."""
    trajectory = _stop_trajectory(speed, accel, decel, jerk)
    return trajectory.at_time(trajectory.duration)[0][0], trajectory.duration


def turning_stop_approach(profile, yaw, velocity, accel, yaw_rate, yaw_accel, unit, step=0.002):
    """Largest travel [m] towards the direction ``unit`` (world) of the robot's path while it
    reacts (t1, command held) and stops, its heading still turning: the translational speed
    follows ruckig's stop at the braking limits along the body-frame direction of ``velocity``,
    the yaw rate ruckig's stop at the yaw axis' emergency limits; the body (and so the path)
    turns meanwhile. ``velocity``, ``accel`` world frame (2,); ``yaw_rate`` [rad/s],
    ``yaw_accel`` [rad/s^2]."""
    v = np.asarray(velocity, float)
    speed = float(np.hypot(*v))
    along = float(np.asarray(accel, float) @ v) / speed
    translational = slice(0, profile.nu - 1)
    translation = _stop_trajectory(
        speed,
        along,
        min(profile.emergency_deceleration[translational]),
        min(profile.emergency_jerk[translational]),
    )
    w0 = abs(yaw_rate)
    turning = _stop_trajectory(
        w0,
        math.copysign(1.0, yaw_rate) * yaw_accel if w0 > 0 else 0.0,
        profile.emergency_deceleration[-1],
        profile.emergency_jerk[-1],
    )
    direction = math.atan2(v[1], v[0]) - yaw  # of the motion, body frame (kept while braking)
    t1 = profile.t1
    times = np.arange(0.0, t1 + max(translation.duration, turning.duration) + step, step)
    braking = np.minimum(np.maximum(times - t1, 0.0), translation.duration)
    slowing = np.minimum(np.maximum(times - t1, 0.0), turning.duration)
    s = np.array([translation.at_time(float(t))[1][0] for t in braking])
    w = np.array([turning.at_time(float(t))[1][0] for t in slowing]) * math.copysign(1, yaw_rate)
    heading = yaw + step * np.concatenate(([0.0], np.cumsum(w)[:-1]))
    angle = heading + direction
    path = np.cumsum(step * s[:, None] * np.column_stack((np.cos(angle), np.sin(angle))), axis=0)
    return float(max(np.max(path @ unit), 0.0))


def eq1_safety_distance(closing: float, params, robot_size: float, radius=None) -> float:
    """Paper Eq. 1 [m], v_rel the closing speed (negative counts as 0)."""
    r_min = params.r_p if radius is None else max(params.r_p, radius)
    return max(closing, 0.0) * params.f_v * (params.t1 + params.t2) + r_min + robot_size


def footprint_reach(profile, bearing: float) -> float:
    """Farthest extent [m] of the footprint rectangle towards ``bearing`` (body frame)."""
    length, width = profile.footprint
    back = -profile.reference_offset  # the rectangle's centre, ahead of the reference point
    c, s = math.cos(bearing), math.sin(bearing)
    return max(
        (back + sx * length / 2) * c + sy * width / 2 * s for sx in (1, -1) for sy in (1, -1)
    )


def braking_shortfall(
    profile, params, pose, velocity, accel, person, yaw_rate=None, yaw_accel=0.0
) -> float:
    """How far [m] the robot would end inside ``person``'s requirement if it braked now
    (<= 0: safe; -inf when the robot does not move towards the person).

    ``pose`` (x, y, yaw) [m, rad], ``velocity`` and ``accel`` the robot's translational velocity
    [m/s] and acceleration [m/s^2] in the world frame, ``person`` a :class:`Person` (true state).
    With ``yaw_rate`` [rad/s] (and ``yaw_accel``) the path turns while the robot stops
    (:func:`turning_stop_approach`, integrated numerically); without, it is straight.
    """
    rel = np.asarray(person.position, float) - np.asarray(pose[:2], float)
    distance = float(np.hypot(*rel))
    unit = rel / distance
    v = np.asarray(velocity, float)
    speed = float(np.hypot(*v))
    if speed <= STILL:
        return -math.inf
    approach = float(v @ unit)
    along = float(np.asarray(accel, float) @ v) / speed  # speeding up along the path
    translational = slice(0, profile.nu - 1)
    decel = min(profile.emergency_deceleration[translational])
    jerk = min(profile.emergency_jerk[translational])
    stop, duration = ruckig_stop(speed, along, decel, jerk)
    robot_travel = (speed * profile.t1 + stop) * approach / speed  # towards the person
    if yaw_rate is not None and yaw_rate != 0.0:
        robot_travel = max(
            robot_travel,
            turning_stop_approach(profile, pose[2], v, accel, yaw_rate, yaw_accel, unit),
        )
    if robot_travel <= STILL:  # not moving towards the person: nothing the robot can do
        return -math.inf
    closing = max(-float(np.asarray(person.velocity, float) @ unit), 0.0)
    person_travel = closing * (profile.t1 + duration)
    bearing = math.atan2(unit[1], unit[0]) - pose[2]
    beyond = max(footprint_reach(profile, bearing) - profile.robot_size, 0.0)
    required = eq1_safety_distance(closing, params, profile.robot_size, person.radius) + beyond
    return robot_travel + person_travel + required - distance


def body_to_world(command, yaw: float, nu: int) -> np.ndarray:
    """Translational body-frame ``command`` (nu,) as a world-frame vector (2,)."""
    vx, vy = command[0], (command[1] if nu == 3 else 0.0)
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([c * vx - s * vy, s * vx + c * vy])
