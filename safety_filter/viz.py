"""Pictures of runs and of the model: top-down zones + speed profile, animations, field contours.

- :func:`plot_run`: the paper's Fig. 6 and Fig. 9 side by side. Left, top-down: each person's
  golden-ratio zones (red safety zone to green distant social zone) stretched by their motion
  (:func:`~safety_filter.proxemics.directional_safety_distance`), their path in blue, the
  robot's path and its camera field of view in light blue, drawn where the robot stopped by the
  engaged person, else at its closest approach. Right: robot speed against the distance to the
  engaged person over the zone bands (Fig. 9); without an engaged person, speed and distance
  to the nearest person over time, on the zone the robot is in.
- :func:`plot_progression`: the paper's Fig. 9 itself, three top-down moments of an approach.
- :func:`animate_run`: the top-down view over time, as a GIF (pillow) or MP4 (ffmpeg).
- :func:`plot_speed_field`: contours of the speed-limit field around one (moving) person.

matplotlib is optional (the ``plot`` extra) and imported only when a function here is called;
figures are drawn with the Agg canvas, so no display is needed.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from .exceptions import InvalidInputError, MissingDependencyError
from .proxemics import (
    ZONE_NAMES,
    ProxemicParams,
    directional_safety_distance,
    motion_heading,
    person_fields,
    speed_limit,
    zone_index,
)
from .sim.log import RunLog
from .types import Person

#: Zone colours from the safety zone (red) to the distant social zone (green), as in Fig. 6.
ZONE_COLOURS: tuple[str, ...] = ("#d62728", "#ff7f0e", "#f2c40f", "#9acd32", "#2ca02c")
#: Horizontal field of view [rad] and drawn range [m] of the robot's camera (ZED 2i: 110 deg).
CAMERA_FOV: float = math.radians(110.0)
CAMERA_RANGE: float = 4.0
PERSON_PATH_COLOUR = "#1f77b4"
FOV_COLOUR = "#9ecae1"


def _matplotlib():
    try:
        import matplotlib
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
    except ImportError as err:
        raise MissingDependencyError("matplotlib", "plot", "plots and animations") from err
    return matplotlib, Figure, FigureCanvasAgg


def _new_figure(size: tuple[float, float], *, panels: int = 1, layout: str | None = "constrained"):
    _, figure_cls, canvas_cls = _matplotlib()
    fig = figure_cls(figsize=size, layout=layout)
    canvas_cls(fig)
    axes = fig.subplots(1, panels, squeeze=False)[0]
    return fig, axes


def zone_outlines(person: Person, params: ProxemicParams, *, samples: int = 181) -> np.ndarray:
    """(5, samples, 2) boundaries [m] of the person's five zones, world frame.

    Boundary i at bearing alpha is ``directional_safety_distance(alpha) * phi**i``; a person
    without a heading gets the full closing-speed term in every direction (as the field does).
    """
    heading = motion_heading(
        np.array([person.velocity]),
        np.array([np.nan if person.heading is None else person.heading]),
        params,
    )[0]
    defined = math.isfinite(heading)
    alpha = np.linspace(-math.pi, math.pi, samples)
    d = directional_safety_distance(
        person.speed, alpha if defined else np.zeros_like(alpha), params, person.radius
    )
    psi = heading if defined else 0.0
    direction = np.stack([np.cos(psi + alpha), np.sin(psi + alpha)], axis=1)
    scale = params.phi ** np.arange(5)
    return (
        np.asarray(person.position)
        + scale[:, None, None] * np.asarray(d)[None, :, None] * direction
    )


def zone_bounds_towards(person: Person, point, params: ProxemicParams) -> list[float]:
    """The five zone boundaries [m] of ``person`` in the direction of ``point`` (x, y) [m]."""
    _, _, d_safety = person_fields(np.asarray(point, dtype=float), [person], params)
    return [float(d_safety[0]) * params.phi**i for i in range(5)]


def _zone_patches(person: Person, params: ProxemicParams, *, samples: int = 121) -> list:
    """One patch per zone ring (between consecutive boundaries), coloured red to green."""
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path as MplPath

    outlines = zone_outlines(person, params, samples=samples)
    line = [MplPath.MOVETO, *[MplPath.LINETO] * (samples - 1)]
    patches = []
    for i in range(5):
        parts, codes = [outlines[i]], list(line)
        if i > 0:
            parts.append(outlines[i - 1][::-1])
            codes += line
        patches.append(PathPatch(MplPath(np.concatenate(parts), codes), facecolor=ZONE_COLOURS[i]))
    return patches


#: With more people than this in view, only the three inner zones are drawn (readability).
CROWD_SIZE: int = 4


def _draw_zones(ax, people: list[Person], params: ProxemicParams, *, alpha: float = 0.45) -> None:
    """All people's zone rings as one collection (no autoscaling: the caller sets the view).

    In a crowd (more than :data:`CROWD_SIZE` people) only the safety, physical-interaction and
    near-social rings are drawn, or the picture turns into one green blur.
    """
    from matplotlib.collections import PatchCollection

    rings = 5 if len(people) <= CROWD_SIZE else 3
    patches = [patch for person in people for patch in _zone_patches(person, params)[:rings]]
    if patches:
        collection = PatchCollection(patches, match_original=True, alpha=alpha, lw=0, zorder=1)
        ax.add_collection(collection, autolim=False)


def _draw_robot(ax, x: float, y: float, yaw: float, size: float = 0.45) -> None:
    """The robot as a triangle pointing along its heading (sensor origin at the tip's base)."""
    from matplotlib.patches import Polygon

    shape = np.array([[size, 0.0], [-0.5 * size, 0.45 * size], [-0.5 * size, -0.45 * size]])
    c, sn = math.cos(yaw), math.sin(yaw)
    world = shape @ np.array([[c, sn], [-sn, c]]) + (x, y)
    ax.add_patch(
        Polygon(world, closed=True, facecolor="black", edgecolor="white", lw=0.8, zorder=6)
    )


def _draw_fov(ax, x: float, y: float, yaw: float):
    from matplotlib.patches import Wedge

    angles = (math.degrees(yaw - CAMERA_FOV / 2), math.degrees(yaw + CAMERA_FOV / 2))
    # A light fill under the zones and its outline above them.
    ax.add_patch(Wedge((x, y), CAMERA_RANGE, *angles, color=FOV_COLOUR, alpha=0.5, lw=0, zorder=0))
    ax.add_patch(
        Wedge(
            (x, y),
            CAMERA_RANGE,
            *angles,
            fill=False,
            edgecolor="#4a90c8",
            lw=1.0,
            ls="--",
            zorder=2,
        )
    )


def _people_at(log: RunLog, k: int) -> list[Person]:
    return [
        Person(
            r["id"],
            (r["x"], r["y"]),
            (r["vx"], r["vy"]),
            r["heading"],
            r.get("radius"),
            engaged=r["engaged"],
        )
        for r in log.ticks[k]["people"]
    ]


def _snapshot_tick(log: RunLog) -> int:
    """The tick to draw the zones at: where the robot stopped by the engaged person, else its
    closest approach to anyone (the last tick if nobody was there)."""
    from .sim.metrics import compute_metrics

    if log.engaged_id() is not None:
        metrics = compute_metrics(log)
        if metrics.time_to_stop is not None:
            return int(np.argmin(np.abs(log.t - metrics.time_to_stop)))
    nearest = _nearest_distance(log)
    return int(np.nanargmin(nearest)) if np.any(np.isfinite(nearest)) else len(log.ticks) - 1


def _nearest_distance(log: RunLog) -> np.ndarray:
    """(T,) distance [m] from the robot to the nearest person per tick (NaN: nobody)."""
    pos = log.robot_position
    out = np.full(len(log.ticks), np.nan)
    for k, tick in enumerate(log.ticks):
        if tick["people"]:
            xy = np.array([(r["x"], r["y"]) for r in tick["people"]])
            out[k] = float(np.min(np.hypot(xy[:, 0] - pos[k, 0], xy[:, 1] - pos[k, 1])))
    return out


def _innermost_zone(log: RunLog) -> np.ndarray:
    """(T,) index into ZONE_NAMES of the innermost zone the robot is in, over all people."""
    params = log.params
    pos = log.robot_position
    out = np.full(len(log.ticks), len(ZONE_NAMES) - 1)
    for k in range(len(log.ticks)):
        people = _people_at(log, k)
        if people:
            _, _, d_safety = person_fields(pos[k], people, params)
            xy = np.array([p.position for p in people])
            distance = np.hypot(xy[:, 0] - pos[k, 0], xy[:, 1] - pos[k, 1])
            out[k] = int(np.min(zone_index(distance, d_safety, phi=params.phi)))
    return out


def _time_profile(ax, log: RunLog) -> None:
    """Robot speed and distance to the nearest person over time, on the zone the robot is in."""
    t = log.t
    zone = _innermost_zone(log)
    edges = np.concatenate([[t[0]], (t[1:] + t[:-1]) / 2, [t[-1]]])
    starts = np.nonzero(np.diff(np.concatenate([[-1], zone])))[0]
    for start, end in zip(starts, [*starts[1:], len(zone)], strict=True):
        if zone[start] < len(ZONE_COLOURS):
            ax.axvspan(edges[start], edges[end], color=ZONE_COLOURS[zone[start]], alpha=0.3, lw=0)
    speed = np.hypot(*log.robot_velocity.T)
    nominal = np.hypot(*log.commands("nominal")[:, :2].T)
    ax.plot(t, nominal, "--", color="grey", lw=1, label="nominal command")
    ax.plot(t, speed, color="black", lw=1.8, label="robot speed")
    ax.set_xlim(t[0], t[-1])
    ax.set_ylim(0.0, max(1.05 * float(max(speed.max(), nominal.max())), 0.1))
    ax.set_xlabel("time [s]  (background: the innermost zone the robot is in)")
    ax.set_ylabel("speed [m/s]")
    ax.grid(alpha=0.3)
    twin = ax.twinx()
    twin.plot(t, _nearest_distance(log), color=PERSON_PATH_COLOUR, lw=1.4, label="nearest person")
    twin.set_ylabel("distance to the nearest person [m]", color=PERSON_PATH_COLOUR)
    twin.set_ylim(bottom=0.0)
    lines = ax.get_legend_handles_labels()[0] + twin.get_legend_handles_labels()[0]
    ax.legend(handles=lines, loc="lower left", fontsize=8)
    ax.set_title("robot speed and nearest person over time")


def _top_down(ax, log: RunLog, k: int, *, view: tuple) -> None:
    """The whole top-down view at tick ``k`` with the full paths."""
    _top_down_static(ax, log, view)
    _top_down_moment(ax, log, k, last=len(log.ticks) - 1, view=view, tracks=log.people_tracks())


def _top_down_static(ax, log: RunLog, view: tuple) -> None:
    """What does not change over a run: start, goal, axes."""
    ax.plot(*log.robot_position[0], "s", color="grey", ms=6, zorder=3, label="robot start")
    goal = log.header.get("goal")
    if goal is not None:
        ax.plot(*goal, "x", color="black", ms=8, zorder=3, label="goal")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_xlim(view[0], view[1])
    ax.set_ylim(view[2], view[3])
    ax.grid(alpha=0.3)


def _top_down_moment(ax, log: RunLog, k: int, *, last: int, view: tuple, tracks: dict) -> None:
    """Zones, people, robot and field of view at tick ``k``; paths up to tick ``last``."""
    params = log.params
    pos = log.robot_position
    x, y = pos[k]
    yaw = log.robot("yaw")[k]
    _draw_fov(ax, x, y, yaw)
    for track in tracks.values():
        shown = track.tick <= last
        if np.any(shown):
            ax.plot(*track.position[shown].T, color=PERSON_PATH_COLOUR, lw=1.2, zorder=3)
    people = [p for p in _people_at(log, k) if _in_view(p.position, view, 3.0)]
    _draw_zones(ax, people, params)
    if people:
        xy = np.array([p.position for p in people])
        ax.scatter(xy[:, 0], xy[:, 1], s=22, color=PERSON_PATH_COLOUR, zorder=4)
        moving = [p for p in people if p.speed > 0.05]
        if moving:
            base = np.array([p.position for p in moving])
            arrow = 0.6 * np.array([p.velocity for p in moving])  # 0.6 s of walking [m]
            ax.quiver(
                base[:, 0],
                base[:, 1],
                arrow[:, 0],
                arrow[:, 1],
                angles="xy",
                scale_units="xy",
                scale=1.0,
                width=0.004,
                color="black",
                zorder=4,
            )
    ax.plot(*pos[: last + 1].T, color="black", lw=1.5, zorder=3, label="robot path")
    _draw_robot(ax, x, y, yaw)


def _in_view(point, view: tuple, margin: float) -> bool:
    return (
        view[0] - margin <= point[0] <= view[1] + margin
        and view[2] - margin <= point[1] <= view[3] + margin
    )


def _zone_legend(ax):
    from matplotlib.artist import Artist
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles: list[Artist] = [
        Patch(color=ZONE_COLOURS[i], alpha=0.5, label=ZONE_NAMES[i].replace("_", " "))
        for i in range(5)
    ]
    handles.append(Patch(color=FOV_COLOUR, alpha=0.5, label="robot field of view"))
    handles.append(Line2D([], [], color=PERSON_PATH_COLOUR, lw=1.2, label="person path"))
    return handles


def _view(
    log: RunLog, margin: float = 2.0, min_aspect: float = 0.6
) -> tuple[float, float, float, float]:
    """Plot limits [m] around the robot's path and the people near it."""
    pos = log.robot_position
    lo, hi = pos.min(axis=0) - margin, pos.max(axis=0) + margin
    near = [
        (r["x"], r["y"])
        for tick in log.ticks
        for r in tick["people"]
        if np.min(np.hypot(pos[:, 0] - r["x"], pos[:, 1] - r["y"])) < 4.0
    ]
    if near:
        pts = np.asarray(near)
        lo = np.minimum(lo, pts.min(axis=0) - 1.5 * margin)
        hi = np.maximum(hi, pts.max(axis=0) + 1.5 * margin)
    # No thinner than min_aspect (height / width) either way, so the zones stay readable.
    size = hi - lo
    centre = (hi + lo) / 2
    size = np.maximum(size, min_aspect * size[::-1])
    lo, hi = centre - size / 2, centre + size / 2
    return (float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1]))


def progression_ticks(log: RunLog) -> tuple[int, int, int]:
    """Ticks of the paper's Fig. 9 stages for the engaged person (else the nearest person):
    (a) the last tick in the public zone (full speed), (b) halfway between (a) and (c) in time,
    (c) the robot's stop (else its closest approach)."""
    stop = _snapshot_tick(log)
    zone = _innermost_zone(log)
    public = np.nonzero(zone[: stop + 1] == len(ZONE_NAMES) - 1)[0]
    first = int(public[-1]) if len(public) else 0
    return first, (first + stop) // 2, stop


def plot_progression(log: RunLog, path: str | Path | None = None) -> Any:
    """The paper's Fig. 9: three top-down moments of the approach, (a) outside the comfort zones
    at full speed, (b) slowing inside them, (c) at the stop. Saved to ``path`` if given."""
    if not log.ticks:
        raise InvalidInputError("log", "the run log has no ticks")
    fig, axes = _new_figure((14.0, 4.0), panels=3)
    view = _view(log)
    tracks = log.people_tracks()
    speed = np.hypot(*log.robot_velocity.T)
    zone = _innermost_zone(log)
    for ax, k, label in zip(axes, progression_ticks(log), "abc", strict=True):
        _top_down_static(ax, log, view)
        _top_down_moment(ax, log, k, last=k, view=view, tracks=tracks)
        name = ZONE_NAMES[int(zone[k])].replace("_", " ")
        ax.set_title(
            f"({label}) t = {log.t[k]:.1f} s, {speed[k]:.2f} m/s, {name} zone", fontsize=10
        )
    handles, _ = axes[0].get_legend_handles_labels()
    fig.legend(
        handles=handles + _zone_legend(axes[0]),
        loc="outside lower center",
        ncol=10,
        fontsize=7,
        frameon=False,
    )
    fig.suptitle(f"{_title(log)}: dynamic zone progression (cf. paper Fig. 9)")
    if path is not None:
        fig.savefig(path, dpi=100)
    return fig


def plot_run(log: RunLog, path: str | Path | None = None, *, title: str | None = None) -> Any:
    """The run figure (see the module docstring); saved to ``path`` (.png, .pdf, .svg) if given.

    Returns the matplotlib Figure.
    """
    if not log.ticks:
        raise InvalidInputError("log", "the run log has no ticks")
    fig, (top, profile) = _new_figure((13.0, 5.2), panels=2)
    k = _snapshot_tick(log)
    _top_down(top, log, k, view=_view(log))
    top.set_title(f"top-down at t = {log.t[k]:.1f} s")
    handles, _ = top.get_legend_handles_labels()
    fig.legend(
        handles=handles + _zone_legend(top),
        loc="outside lower left",
        ncol=5,
        fontsize=7,
        frameon=False,
    )

    engaged = log.engaged_id()
    if engaged is not None:
        _speed_profile(profile, log, engaged, k)
    else:
        _time_profile(profile, log)
    fig.suptitle(title or _title(log))
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig


def _title(log: RunLog) -> str:
    scenario, robot = log.header.get("scenario") or "run", log.header.get("robot")
    return f"{scenario} ({robot})" if robot else scenario


def _speed_profile(ax, log: RunLog, ref: int | str, k_snapshot: int) -> None:
    params = log.params
    track = log.people_tracks()[ref]
    pos = log.robot_position[track.tick]
    rel = track.position - pos
    distance = np.hypot(rel[:, 0], rel[:, 1])
    speed = np.hypot(*log.robot_velocity[track.tick].T)
    nominal = np.hypot(*log.commands("nominal")[track.tick, :2].T)
    # Zone bands for the person's state at the snapshot, towards the robot.
    people = {p.id: p for p in _people_at(log, min(k_snapshot, len(log.ticks) - 1))}
    person = people.get(ref)
    if person is None:
        person = Person(ref, tuple(track.position[-1]), tuple(track.velocity[-1]))
    robot_xy = log.robot_position[k_snapshot]
    bounds = [0.0, *zone_bounds_towards(person, robot_xy, params)]
    top = max(float(distance.max()), bounds[-1] * 1.1)
    for i in range(5):
        ax.axvspan(bounds[i], bounds[i + 1], color=ZONE_COLOURS[i], alpha=0.25, lw=0)
        ax.text(
            (bounds[i] + bounds[i + 1]) / 2,
            0.98,
            ZONE_NAMES[i].replace("_", " "),
            rotation=90,
            ha="center",
            va="top",
            fontsize=7,
            transform=ax.get_xaxis_transform(),
        )
    ax.plot(distance, nominal, "--", color="grey", lw=1, label="nominal command")
    ax.plot(distance, speed, color="black", lw=1.8, label="robot speed")
    ax.plot(distance[-1], speed[-1], "o", color="black", ms=5)
    ax.set_xlim(top, 0.0)
    ax.set_ylim(0.0, max(1.05 * float(max(speed.max(), nominal.max())), 0.1))
    ax.set_xlabel(f"distance to person {ref} [m]  (robot approaches to the right)")
    ax.set_title(f"robot speed against distance (zones as at t = {log.t[k_snapshot]:.1f} s)")
    ax.set_ylabel("speed [m/s]")
    ax.legend(loc="lower left", fontsize=8)
    ax.grid(alpha=0.3)


def animate_run(
    log: RunLog, path: str | Path, *, speed: float = 1.0, max_frames: int = 80, dpi: int = 80
) -> Path:
    """Animate the top-down view of a run; ``.gif`` via pillow, ``.mp4`` via ffmpeg.

    Frames are every s-th tick, s chosen so there are at most ``max_frames``; each frame shows
    for s control periods divided by ``speed`` (1.0: the animation plays in real time; the
    title says the playback speed). Each frame reads out the time, the robot's speed, the
    distance to the nearest person and their safety distance, and the filter's status; the
    legend names the zones and marks. The axes are rendered once and each frame draws only what
    moves (blitting), so a GIF of 80 frames takes a few seconds. Returns the path written.

    Raises:
        MissingDependencyError: matplotlib (or pillow for GIF) missing.
        InvalidInputError: unknown suffix, ``.mp4`` without ffmpeg on the PATH, an empty log,
            or a ``speed`` that is not > 0.
    """
    _matplotlib()
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".gif", ".mp4"):
        raise InvalidInputError("path", f"expected a .gif or .mp4 file, got {path.name!r}")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise InvalidInputError("path", "MP4 needs ffmpeg on the PATH; write a .gif instead")
    if not (math.isfinite(speed) and speed > 0):
        raise InvalidInputError("speed", f"must be > 0, got {speed}")
    try:
        from PIL import Image
    except ImportError as err:
        raise MissingDependencyError("pillow", "plot", "animations") from err
    if not log.ticks:
        raise InvalidInputError("log", "the run log has no ticks")
    step = max(1, math.ceil(len(log.ticks) / max_frames))
    frames = np.arange(0, len(log.ticks), step)
    # GIF frame times are whole hundredths of a second: say the speed that results.
    frame_ms = max(10, 10 * round(step * log.dt * 100 / speed))
    played = step * log.dt * 1000 / frame_ms
    view = _view(log)
    tracks = log.people_tracks()
    fig, (ax,) = _new_figure((9.0, 5.0), layout=None)
    fig.set_dpi(dpi)
    fig.subplots_adjust(left=0.07, right=0.76, bottom=0.1, top=0.9)
    _top_down_static(ax, log, view)
    pace = "in real time" if abs(played - 1.0) < 0.05 else f"at {played:.2g}x real time"
    end = log.t[-1]
    ax.set_title(f"{_title(log)}: {end:.1f} s run, playing {pace}", fontsize=10)
    fig.legend(
        handles=_animation_legend(ax),
        loc="center right",
        fontsize=8,
        frameon=False,
        bbox_to_anchor=(1.0, 0.5),
    )
    kinds = ("lines", "patches", "collections", "texts")
    static = {kind: len(getattr(ax, kind)) for kind in kinds}
    canvas = fig.canvas
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)

    images = []
    for k in frames:
        for kind, keep in static.items():
            for artist in list(getattr(ax, kind))[keep:]:
                artist.remove()
        _top_down_moment(ax, log, int(k), last=int(k), view=view, tracks=tracks)
        ax.text(
            0.01,
            0.99,
            _readout(log, int(k)),
            transform=ax.transAxes,
            va="top",
            fontsize=8,
            family="monospace",
            bbox={"facecolor": "white", "alpha": 0.85, "lw": 0},
            zorder=10,
        )
        canvas.restore_region(background)
        moving = [a for kind in kinds for a in list(getattr(ax, kind))[static[kind] :]]
        for artist in sorted(moving, key=lambda a: a.get_zorder()):
            ax.draw_artist(artist)
        width, height = canvas.get_width_height()
        images.append(
            Image.frombuffer("RGBA", (width, height), bytes(canvas.buffer_rgba())).convert("RGB")
        )
    path.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".gif":
        images[0].save(path, save_all=True, append_images=images[1:], duration=frame_ms, loop=0)
    else:
        _write_mp4(path, images, 1000 / frame_ms)
    return path


def _readout(log: RunLog, k: int) -> str:
    """The numbers of tick ``k``: time, robot speed, nearest person and their safety distance."""
    tick = log.ticks[k]
    speed = math.hypot(tick["robot"]["vx"], tick["robot"]["vy"])
    lines = [f"t = {tick['t']:4.1f} s   robot {speed:4.2f} m/s   filter: {tick['status']}"]
    people = _people_at(log, k)
    if people:
        position = log.robot_position[k]
        _, _, d_safety = person_fields(position, people, log.params)
        xy = np.array([p.position for p in people])
        distance = np.hypot(xy[:, 0] - position[0], xy[:, 1] - position[1])
        i = int(np.argmin(distance))
        lines.append(
            f"nearest person {distance[i]:4.2f} m   safety distance {float(d_safety[i]):4.2f} m"
        )
    return "\n".join(lines)


def _animation_legend(ax) -> list:
    """Legend entries of the animation: the marks of the top-down view, then the zones."""
    from matplotlib.lines import Line2D

    marks = ax.get_legend_handles_labels()[0]
    marks += [
        Line2D([], [], color="black", lw=1.5, label="robot path"),
        Line2D([], [], marker=">", ls="", color="black", ms=8, label="robot (heading)"),
        Line2D([], [], marker="o", ls="", color=PERSON_PATH_COLOUR, ms=5, label="person"),
        Line2D(
            [],
            [],
            marker=r"$\rightarrow$",
            ls="",
            color="black",
            ms=10,
            label="person velocity (0.6 s)",
        ),
    ]
    return marks + _zone_legend(ax)


def _write_mp4(path: Path, images: list, fps: float) -> None:
    """Encode RGB frames with ffmpeg (H.264, yuv420p)."""
    import subprocess

    width, height = images[0].size
    command = [
        "ffmpeg", "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24",
        "-s", f"{width}x{height}", "-r", f"{fps:g}", "-i", "-",
        "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-pix_fmt", "yuv420p", str(path),
    ]  # fmt: skip
    data = b"".join(image.tobytes() for image in images)
    done = subprocess.run(command, input=data, capture_output=True, timeout=120, check=False)
    if done.returncode != 0:
        message = done.stderr.decode(errors="replace").strip().splitlines()
        raise InvalidInputError(
            "path", f"ffmpeg failed: {message[-1] if message else done.returncode}"
        )


def plot_speed_field(
    person: Person,
    params: ProxemicParams | None = None,
    path: str | Path | None = None,
    *,
    extent: float = 5.0,
    resolution: int = 201,
) -> Any:
    """Contours of the speed-limit field [m/s] around ``person``, ``extent`` [m] each way.

    The golden-ratio zone boundaries are drawn on top (red to green) and the person's velocity
    as an arrow. Saved to ``path`` if given; returns the Figure.
    """
    params = params or ProxemicParams()
    if not (math.isfinite(extent) and extent > 0) or resolution < 10:
        raise InvalidInputError("extent", "extent must be > 0 [m] and resolution >= 10")
    cx, cy = person.position
    xs = np.linspace(cx - extent, cx + extent, resolution)
    ys = np.linspace(cy - extent, cy + extent, resolution)
    grid = np.stack(np.meshgrid(xs, ys), axis=-1)
    value = speed_limit(grid, [person], params)
    fig, (ax,) = _new_figure((7.0, 6.0))
    levels = np.linspace(0.0, params.amplitude, 11)
    filled = ax.contourf(xs, ys, value, levels=levels, cmap="Greys_r", vmin=-0.15)
    ax.contour(xs, ys, value, levels=levels, colors="white", linewidths=0.4, alpha=0.5)
    fig.colorbar(filled, ax=ax, label="speed limit [m/s]")
    outlines = zone_outlines(person, params)
    for i in range(5):
        ax.plot(
            *outlines[i].T, color=ZONE_COLOURS[i], lw=1.6, label=ZONE_NAMES[i].replace("_", " ")
        )
    ax.plot(cx, cy, "o", color="white", ms=5)
    if person.speed > 0:
        ax.arrow(
            cx,
            cy,
            *(np.asarray(person.velocity) / max(person.speed, 1e-9)),
            width=0.05,
            color="white",
        )
    ax.set_aspect("equal")
    ax.set_xlim(xs[0], xs[-1])
    ax.set_ylim(ys[0], ys[-1])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    heading = (
        f", walking {math.degrees(math.atan2(person.velocity[1], person.velocity[0])):.0f} deg"
    )
    ax.set_title(
        f"speed-limit field, person at {person.speed:.2f} m/s"
        f"{heading if person.speed > 0 else ''} (arrow: 1 m along it)\n"
        f"sigma_0 {params.sigma_0} m, A {params.amplitude} m/s, robot_size "
        f"{params.robot_size} m; lines: zone boundaries towards a robot there",
        fontsize=9,
    )
    ax.legend(loc="upper left", fontsize=7, framealpha=0.8)
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig


__all__ = [
    "ZONE_COLOURS",
    "animate_run",
    "plot_progression",
    "plot_run",
    "plot_speed_field",
    "zone_bounds_towards",
    "zone_outlines",
]
