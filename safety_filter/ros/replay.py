"""Offline replay of a rosbag2 through the filter, exactly as the node would run it.

Messages are read in recorded order; the node's logic (:class:`~.core.NodeCore`, same timing
rules) ticks at the parameters' fixed rate on the bag's clock (receive timestamps). Written to
``out``:

- ``bag/``: a copy of every original message plus the safe command on ``/safety_filter/cmd_vel``
  (the input's type) and the state on ``/safety_filter/state`` (std_msgs/String), same storage
  as the input;
- ``report.md``: where the filter changed or stopped the command and why, smallest margins per
  person, the figure ``replay.png`` (extra ``plot``);
- ``metrics.json``: the figures of the report.
"""

from __future__ import annotations

import json
import math
import re
from collections import Counter
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import cast

from ..exceptions import InvalidInputError
from ..types import Command
from . import bags
from .core import NodeCore, TickOutput
from .params import NodeParams

#: Topics the replay adds to the output bag.
SAFE_CMD_TOPIC = "/safety_filter/cmd_vel"
STATE_TOPIC = "/safety_filter/state"
TWIST = "geometry_msgs/msg/Twist"
#: Numbers in a reason (ages, margins): reasons differing only there make one episode.
_NUMBER = re.compile(r"[-+]?\d+(\.\d+)?")
TWIST_STAMPED = "geometry_msgs/msg/TwistStamped"


@dataclass
class ReplayResult:
    """What a replay found. Times [s] from the bag's first message.

    Attributes:
        ticks: (t, nominal vx, safe vx or None, status, reason) per tick.
        episodes: maximal runs of ticks with the same non-free status and reason (up to the
            numbers in it; the first tick's reason is kept): dicts of start, end [s], status,
            reason, ticks.
        people: per person id, the smallest margin [m] and distance [m] seen and when.
        margins: per person id, (t, margin [m]) per tick they were considered.
        metrics: the summary (see :meth:`summary`).
    """

    ticks: list[tuple] = field(default_factory=list)
    episodes: list[dict] = field(default_factory=list)
    people: dict = field(default_factory=dict)
    margins: dict = field(default_factory=dict)
    metrics: dict = field(default_factory=dict)


def _match(connections, topic: str, option: str, expected: tuple[str, ...]):
    name = topic if topic.startswith("/") else "/" + topic
    found = [c for c in connections if c.topic in (name, name[1:])]
    if not found:
        topics = sorted({c.topic for c in connections})
        raise InvalidInputError(option, f"no topic {name} in the bag (it has {topics})")
    if found[0].msgtype not in expected:
        raise InvalidInputError(
            option, f"{name} carries {found[0].msgtype}, expected {' or '.join(expected)}"
        )
    return found


def replay(
    bag: str | Path,
    out: str | Path,
    params: NodeParams | None = None,
    *,
    cmd_topic: str | None = None,
    people_topic: str | None = None,
    odom_topic: str | None = None,
) -> ReplayResult:
    """Replay ``bag`` through the filter and write the outputs to ``out`` (module docstring).

    Topics default to the parameters' ``cmd_vel_in_topic``, ``people_topic`` and ``odom_topic``.
    Raises InvalidInputError naming the argument for a missing bag, topic or existing output.
    """
    rosbag2, _ = bags.rosbags()
    params = params or NodeParams()
    bag, out = Path(bag), Path(out)
    if not (bag / "metadata.yaml").is_file():
        raise InvalidInputError("BAG", f"{bag} is not a rosbag2 folder (no metadata.yaml)")
    out_bag = out / "bag"
    if out_bag.exists():
        raise InvalidInputError("--out", f"{out_bag} exists already")
    store = bags.typestore()
    try:
        reader = rosbag2.Reader(bag)
        reader.open()
    except rosbag2.ReaderError as err:
        raise InvalidInputError("BAG", f"cannot read {bag}: {err}") from err
    try:
        cmd = _match(
            reader.connections,
            cmd_topic or params.cmd_vel_in_topic,
            "--cmd-topic",
            (TWIST, TWIST_STAMPED),
        )
        cmd_type = cmd[0].msgtype
        people = _match(
            reader.connections,
            people_topic or params.people_topic,
            "--people-topic",
            ("people_msgs/msg/People",),
        )
        odom = _match(
            reader.connections,
            odom_topic or params.odom_topic,
            "--odom-topic",
            ("nav_msgs/msg/Odometry",),
        )
        params = NodeParams.from_mapping(
            {**params.to_mapping(), "enable_stamped_cmd_vel": cmd_type == TWIST_STAMPED}
        )
        out.mkdir(parents=True, exist_ok=True)
        result = _run(reader, store, params, cmd, people, odom, out_bag, bags.storage_of(bag))
    finally:
        reader.close()
    result.metrics.update(
        bag=str(bag),
        storage=bags.storage_of(bag),
        cmd_topic=cmd[0].topic,
        people_topic=people[0].topic,
        odom_topic=odom[0].topic,
        rate=params.rate,
        robot=params.robot,
        output_bag=str(out_bag),
    )
    figure = _figure(result, out / "replay.png")
    result.metrics["figure"] = str(figure) if figure else None
    (out / "metrics.json").write_text(json.dumps(result.metrics, indent=2) + "\n")
    (out / "report.md").write_text(report_text(result))
    return result


def _run(reader, store, params, cmd, people, odom, out_bag: Path, storage: str) -> ReplayResult:
    from ..filter import SafetyFilter

    # offline: no wall-clock limit, so a replay's verdicts never depend on machine load
    core = NodeCore(params, SafetyFilter(replace(params.filter_config(), time_limit=None)))
    roles = {c.id: "cmd" for c in cmd} | {c.id: "people" for c in people}
    roles |= {c.id: "odom" for c in odom}
    result = ReplayResult()
    with bags.writer(out_bag, storage) as writer:
        copies = {c.id: _copy_connection(writer, c, store) for c in reader.connections}
        source = cmd[0]
        safe = _copy_connection(writer, source, store, topic=SAFE_CMD_TOPIC)
        state = writer.add_connection(STATE_TOPIC, "std_msgs/msg/String", typestore=store)
        start = None
        count = 0  # ticks done; tick k runs at k * period [s]
        nominal_vx = math.nan
        for connection, timestamp, raw in reader.messages():
            if start is None:
                start = timestamp
            now = (timestamp - start) * 1e-9
            while count * params.period <= now:
                _tick(
                    core,
                    result,
                    store,
                    writer,
                    safe,
                    state,
                    count * params.period,
                    start,
                    nominal_vx,
                )
                count += 1
            if copies[connection.id] is not None:
                writer.write(copies[connection.id], timestamp, raw)
            role = roles.get(connection.id)
            if role is None:
                continue
            message = store.deserialize_cdr(raw, connection.msgtype)
            if role == "cmd":
                core.on_command_message(message, now)
                twist = message.twist if params.enable_stamped_cmd_vel else message
                nominal_vx = twist.linear.x
            elif role == "odom":
                core.on_odometry_message(message, now)
            else:
                core.on_people_message(message, now)
    result.metrics.update(_summary(result, params))
    result.metrics["not_copied"] = sorted(
        {c.topic for c in reader.connections if copies[c.id] is None}
    )
    return result


def _copy_connection(writer, connection, store, topic: str | None = None):
    """The output connection for an input one (None when its type cannot be written)."""
    qos = connection.ext.offered_qos_profiles
    topic = topic or connection.topic
    if connection.msgdef.data and connection.digest:
        return writer.add_connection(
            topic,
            connection.msgtype,
            msgdef=connection.msgdef.data,
            rihs01=connection.digest,
            offered_qos_profiles=qos,
        )
    if connection.msgtype in store.types:
        return writer.add_connection(
            topic, connection.msgtype, typestore=store, offered_qos_profiles=qos
        )
    return None


def _tick(core, result, store, writer, safe, state, t: float, start: int, nominal_vx: float):
    out: TickOutput = core.tick(t)
    stamp_ns = start + round(t * 1e9)
    vx = None if out.command is None else out.command.vx
    result.ticks.append((t, nominal_vx, vx, out.status, out.reason))
    if out.command is not None:
        writer.write(safe, stamp_ns, _safe_message(store, core.params, out, stamp_ns))
        text = store.types["std_msgs/msg/String"](data=out.state_text)
        writer.write(state, stamp_ns, store.serialize_cdr(text, "std_msgs/msg/String"))
    _episode(result, t, out)
    if out.result is None:
        return
    for person in out.result.diagnostics["people"]:
        pid = str(person["id"])
        result.margins.setdefault(pid, []).append((t, person["margin"]))
        best = result.people.setdefault(
            pid, {"min_margin": math.inf, "min_distance": math.inf, "at": t}
        )
        if person["margin"] < best["min_margin"]:
            best.update(min_margin=person["margin"], at=t, zone=person["zone"])
        best["min_distance"] = min(best["min_distance"], person["distance"])


def _safe_message(store, params: NodeParams, out: TickOutput, stamp_ns: int) -> bytes:
    types = store.types
    vector = types["geometry_msgs/msg/Vector3"]
    command = cast(Command, out.command)  # written only with a command
    twist = types[TWIST](
        linear=vector(x=command.vx, y=command.vy, z=0.0),
        angular=vector(x=0.0, y=0.0, z=command.wz),
    )
    if not params.enable_stamped_cmd_vel:
        return store.serialize_cdr(twist, TWIST)
    sec, nanosec = divmod(stamp_ns, 10**9)
    header = types["std_msgs/msg/Header"](
        stamp=types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec),
        frame_id=params.base_frame_id,
    )
    return store.serialize_cdr(types[TWIST_STAMPED](header=header, twist=twist), TWIST_STAMPED)


def _episode(result: ReplayResult, t: float, out: TickOutput) -> None:
    if out.status == "free" or out.command is None:
        return
    last = result.episodes[-1] if result.episodes else None
    key = (out.status, _NUMBER.sub("#", out.reason))
    if (
        last is not None
        and (last["status"], _NUMBER.sub("#", last["reason"])) == key
        and last["open"]
    ):
        last.update(end=t, ticks=last["ticks"] + 1)
        return
    if last is not None:
        last["open"] = False
    result.episodes.append(
        {"start": t, "end": t, "status": out.status, "reason": out.reason, "ticks": 1, "open": True}
    )


def _summary(result: ReplayResult, params: NodeParams) -> dict:
    for episode in result.episodes:
        episode.pop("open", None)
    statuses = Counter(status for *_, status, _ in result.ticks)
    published = [row for row in result.ticks if row[2] is not None]
    changed = [row for row in published if not math.isnan(row[1]) and abs(row[1] - row[2]) > 1e-3]
    margins = [p["min_margin"] for p in result.people.values()]
    return {
        "ticks": len(result.ticks),
        "published": len(published),
        "statuses": dict(statuses),
        "changed_ticks": len(changed),
        "largest_speed_reduction": max((row[1] - row[2] for row in changed), default=0.0),
        "constrained_time": statuses.get("constrained", 0) * params.period,
        "stop_time": statuses.get("stop", 0) * params.period,
        "min_margin": min(margins, default=None),
        "people": {pid: dict(value) for pid, value in result.people.items()},
        "episodes": result.episodes,
    }


def _figure(result: ReplayResult, path: Path) -> Path | None:
    """Nominal and safe forward speed, and each person's margin, over time (None without
    matplotlib)."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    fig, (speed, margin) = plt.subplots(2, 1, sharex=True, figsize=(8, 5.5))
    t = [row[0] for row in result.ticks]
    speed.plot(t, [row[1] for row in result.ticks], label="nominal vx", color="0.5")
    speed.plot(t, [math.nan if row[2] is None else row[2] for row in result.ticks], label="safe vx")
    colours = {"constrained": "tab:orange", "stop": "tab:red", "invalid_input": "tab:purple"}
    for episode in result.episodes:
        speed.axvspan(episode["start"], episode["end"], color=colours[episode["status"]], alpha=0.2)
    speed.set_ylabel("forward speed [m/s]")
    speed.legend(loc="upper right", fontsize=8)
    speed.set_title("replay (shaded: constrained orange, stop red)")
    for pid, rows in result.margins.items():
        margin.plot([r[0] for r in rows], [r[1] for r in rows], label=f"person {pid}")
    margin.axhline(0.0, color="k", lw=0.8)
    margin.set_ylabel("margin to safety requirement [m]")
    margin.set_xlabel("time from the bag's start [s]")
    if result.margins:
        margin.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def report_text(result: ReplayResult) -> str:
    """The Markdown report of a replay."""
    m = result.metrics
    lines = [
        "# safety-filter replay",
        "",
        f"Bag `{m['bag']}` ({m['storage']}): commands `{m['cmd_topic']}`, people "
        f"`{m['people_topic']}`, odometry `{m['odom_topic']}`; robot {m['robot']}, "
        f"{m['rate']:g} Hz. Safe command in `{m['output_bag']}` on `{SAFE_CMD_TOPIC}`, state "
        f"on `{STATE_TOPIC}`.",
        "",
        f"{m['ticks']} ticks, {m['published']} published; statuses: "
        + ", ".join(f"{k} {v}" for k, v in sorted(m["statuses"].items()))
        + f". The safe forward speed differed from the nominal one by more than 1 mm/s on "
        f"{m['changed_ticks']} ticks (largest reduction {m['largest_speed_reduction']:.3f} m/s).",
        "",
        "## Where the filter changed or stopped the command",
        "",
    ]
    if result.episodes:
        lines += ["| from [s] | to [s] | status | reason |", "|---|---|---|---|"]
        lines += [
            f"| {e['start']:.2f} | {e['end']:.2f} | {e['status']} | {e['reason'] or '-'} |"
            for e in result.episodes
        ]
    else:
        lines.append("Nowhere: every tick passed the nominal command (shaped).")
    lines += ["", "## Smallest margin per person", ""]
    if result.people:
        lines += [
            "| person | smallest margin [m] | at [s] | zone then | closest [m] |",
            "|---|---|---|---|---|",
        ]
        lines += [
            f"| {pid} | {p['min_margin']:+.3f} | {p['at']:.2f} | {p.get('zone', '-')} | "
            f"{p['min_distance']:.3f} |"
            for pid, p in sorted(result.people.items())
        ]
    else:
        lines.append("Nobody came within a public zone.")
    lines += ["", "Margin: distance minus the person's safety requirement (negative: inside)."]
    if m.get("figure"):
        lines += ["", f"![replay]({Path(m['figure']).name})"]
    else:
        lines += ["", "No figure: install the `plot` extra (matplotlib)."]
    if m.get("not_copied"):
        lines += [
            "",
            "Not copied to the new bag (no message definition in the bag, type unknown here): "
            + ", ".join(f"`{t}`" for t in m["not_copied"])
            + ".",
        ]
    return "\n".join(lines) + "\n"


__all__ = ["SAFE_CMD_TOPIC", "STATE_TOPIC", "ReplayResult", "replay", "report_text"]
