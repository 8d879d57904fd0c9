"""Synthetic run logs for metric and plot tests (no filter involved).

The robot's speed is written by hand: these logs test the bookkeeping of metrics and plots, not
the filter's behaviour.
"""

from __future__ import annotations

import math

from safety_filter.proxemics import ProxemicParams
from safety_filter.sim.log import RunLog, jsonable


def header(**extra) -> dict:
    return {
        "type": "header",
        "scenario": "synthetic",
        "robot": "scout_mini",
        "seed": 0,
        "dt": 0.1,
        "duration": 20.0,
        "kinematics": "unicycle",
        "proxemics": jsonable(ProxemicParams.paper("scout_mini")),
        "goal": None,
        "goal_tolerance": 0.3,
        **extra,
    }


def tick(t, x, y, vx, vy=0.0, people=(), status="constrained", nominal=None, tick_time=1e-3):
    return {
        "type": "tick",
        "t": t,
        "robot": {
            "x": x,
            "y": y,
            "yaw": math.atan2(vy, vx) if vx or vy else 0.0,
            "vx": vx,
            "vy": vy,
            "wz": 0.0,
        },
        "nominal": list(nominal or (1.0, 0.0, 0.0)),
        "command": [math.hypot(vx, vy), 0.0, 0.0],
        "status": status,
        "reason": "",
        "tick_time": tick_time,
        "people": [
            {
                "id": pid,
                "x": px,
                "y": py,
                "vx": pvx,
                "vy": pvy,
                "heading": math.pi,
                "radius": None,
                "engaged": eng,
            }
            for pid, px, py, pvx, pvy, eng in people
        ],
        "seen": [p[0] for p in people],
        "diagnostics": {},
    }


def approach_log(stop_at: float = 9.0, person_x: float = 10.0, dt: float = 0.1) -> RunLog:
    """Robot drives +x at 1 m/s, brakes at 1 m/s^2 to rest at x = stop_at; person stands at
    (person_x, 0), engaged. The run continues 2 s at rest."""
    ticks = []
    x, v, t = 0.0, 0.0, 0.0
    brake_from = stop_at - 0.5  # v^2 / (2 a) with v = 1, a = 1
    person = [(1, person_x, 0.0, 0.0, 0.0, True)]
    rest = 0.0
    while rest < 2.0:
        ticks.append(tick(t, x, 0.0, v, people=person, tick_time=1e-3 * (1 + (len(ticks) % 10))))
        if x < brake_from:
            v = min(1.0, v + 1.0 * dt)
        else:
            v = max(0.0, v - 1.0 * dt)
        if v == 0.0 and x > 1.0:
            rest += dt
        x += v * dt
        t += dt
    log = RunLog(header(dt=dt), ticks)
    log.end = {"type": "end", "reason": "settled", "ticks": len(ticks)}
    return log
