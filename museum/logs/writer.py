"""Write one episode's log: an MCAP file, zstd chunks, CRCs, summary and indexes, written atomically.

Log time of every message is simulated time (step * dt), so the same seed gives the same bytes.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from mcap.well_known import MessageEncoding, SchemaEncoding
from mcap.writer import CompressionType, IndexType, Writer
from mcap_protobuf.schema import register_schema

from museum.config import Config, identity, identity_hash, velocity_policy
from museum.files.atomic import atomic_open
from museum.logs.schemas import (
    FULL_RATE_TOPICS,
    SUMMARY_SCHEMA,
    TOPICS,
    WORLD_STATE,
    message_class,
    world_state_class,
)
from museum.logs.wire import encode_block
from museum.model.episode import EpisodeResult, episode_row
from museum.model.kernel_data import DECISION_COLUMN, N_DECISION_FIELDS
from museum.model.provenance import provenance
from museum.model.states import state_counts

PROFILE = "museum"


class _Channels:
    """Registers each topic's schema and channel on first use."""

    def __init__(self, writer: Writer):
        self.writer = writer
        self.ids: dict[str, int] = {}

    def protobuf(self, topic: str, message_class) -> int:
        if topic not in self.ids:
            schema_id = register_schema(self.writer, message_class)
            self.ids[topic] = self.writer.register_channel(topic, MessageEncoding.Protobuf, schema_id)
        return self.ids[topic]

    def json(self, topic: str, schema: dict) -> int:
        if topic not in self.ids:
            schema_id = self.writer.register_schema(
                TOPICS[topic], SchemaEncoding.JSONSchema, json.dumps(schema).encode()
            )
            self.ids[topic] = self.writer.register_channel(topic, MessageEncoding.JSON, schema_id)
        return self.ids[topic]


class _InLogTimeOrder:
    """Collects messages (the ``add_message`` of an MCAP writer) and writes them sorted by log time, ties
    in the order they came: each topic is built on its own, but a chunk should hold its messages in time
    order (``pymcap-cli doctor``: NON_MONOTONIC_LOG_TIME). Costs one sort of a few hundred tuples."""

    def __init__(self):
        self.messages: list[tuple[int, int, int, bytes, int]] = []

    def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int, sequence: int = 0):
        self.messages.append((log_time, len(self.messages), channel_id, data, sequence))

    def write_to(self, writer: Writer, full_rate: set[int]) -> None:
        """Write the light channels, then the ``full_rate`` channels, each in time order and each in
        chunks of its own (``flush`` ends a chunk): the analysis reads the summary and events through the
        chunk index without decompressing the state and poses. Two time ranges that overlap are valid MCAP,
        and players merge them by log time."""
        ordered = sorted(self.messages, key=lambda m: (m[0], m[1]))
        for group in (False, True):
            for log_time, _, channel_id, data, sequence in ordered:
                if (channel_id in full_rate) == group:
                    writer.add_message(channel_id, log_time, data, log_time, sequence=sequence)
            writer.flush()


def _dumps(obj: dict) -> bytes:
    return json.dumps(obj, separators=(",", ":"), allow_nan=False).encode()


def write_episode(
    path: Path,
    cfg: Config,
    result: EpisodeResult,
    config_yaml: str | None = None,
    row: dict | None = None,
    ident: dict | None = None,
) -> None:
    """Write ``result`` (which must carry a trace) to ``path``; a crash leaves no file at ``path``. ``row``
    and ``ident`` are the episode's row and the config's identity, when the caller has them already."""
    trace = result.trace
    if trace is None:
        raise ValueError("write_episode needs an EpisodeResult recorded with record=True")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    dt_ns = int(round(cfg.scenario.dt * 1e9))
    steps = trace.weight.shape[0]
    with atomic_open(path) as stream:
        # no attachment index: museum writes no attachments, and the upstream writer would point a summary
        # offset at the empty group (pymcap-cli doctor: SUMMARY_OFFSET_WITHOUT_GROUP)
        indexes = IndexType.ALL & ~IndexType.ATTACHMENT
        writer = Writer(stream, compression=CompressionType.ZSTD, enable_crcs=True, enable_data_crcs=True,
                        index_types=indexes)  # fmt: skip
        writer.start(profile=PROFILE, library="museum")
        ch = _Channels(writer)
        writer.add_metadata("config", {"yaml": config_yaml or ""})
        writer.add_metadata(
            "episode",
            {
                "index": str(result.episode),
                "seed": str(result.seed),
                "steps": str(steps),
                **provenance(),
            },
        )
        queue = _InLogTimeOrder()
        if cfg.record.state:
            _write_world(queue, ch, cfg, trace, dt_ns)
        _write_poses(queue, ch, cfg, trace, dt_ns)
        _write_weights(queue, ch, cfg, trace, dt_ns)
        if trace.decisions.shape[0] or cfg.mode.name == "learn":
            _write_decisions(queue, ch, cfg, trace.decisions, dt_ns)
        # the job's own row, so the analysis sees what the job printed (minus wall time: not reproducible)
        ident = identity(cfg) if ident is None else ident
        row = {
            k: v
            for k, v in (episode_row(cfg, result, ident) if row is None else row).items()
            if k != "seconds"
        }
        summary = {"episode": result.episode, "seed": result.seed, "steps": steps, "row": row,
                   "config_hash": identity_hash(ident), "identity": ident, "code": row["code"]}  # fmt: skip
        t_end = (steps - 1) * dt_ns
        queue.add_message(ch.json("/episode/summary", SUMMARY_SCHEMA), t_end, _dumps(summary), t_end)
        queue.write_to(writer, {ch.ids[t] for t in FULL_RATE_TOPICS if t in ch.ids})
        writer.finish()


def _write_world(writer: _InLogTimeOrder, ch: _Channels, cfg: Config, trace, dt_ns: int) -> None:
    channel = ch.protobuf("/world/state", world_state_class())
    steps, n_r = trace.weight.shape
    n_t = trace.target_xy.shape[1]
    block = cfg.record.block_steps
    as_stored = np.ascontiguousarray  # a copy only where the trace's dtype is not the stored one
    for first in range(0, steps, block):
        last = min(first + block, steps)
        data = encode_block(
            WORLD_STATE,
            first_step=first,
            n_steps=last - first,
            n_robots=n_r,
            n_targets=n_t,
            dt=cfg.scenario.dt,
            robot_xy_f32=as_stored(trace.robot_xy[first:last], "<f4"),
            target_xy_f32=as_stored(trace.target_xy[first:last], "<f4"),
            observed_u32=as_stored(trace.observed[first:last], "<u4"),
            weight_f32=as_stored(trace.weight[first:last], "<f4"),
            state_u8=as_stored(trace.state[first:last], "u1"),
        )
        writer.add_message(channel, first * dt_ns, data, first * dt_ns, sequence=first)


_POSE_ENTRY = np.frombuffer(
    bytes.fromhex("1a1f0a1209" + "00" * 8 + "11" + "00" * 8 + "120921000000000000f03f"), np.uint8
)
"""one entry of ``foxglove.PosesInFrame.poses`` as protobuf writes it: the position's x at bytes 5-12 and y
at 14-21 (z = 0 is left out), then the identity orientation (w = 1)"""


def pose_messages(xy: np.ndarray, times_ns: list[int]) -> list[bytes]:
    """The serialized ``foxglove.PosesInFrame`` (frame "world", identity orientations) of each sample of
    ``xy`` ((samples, n, 2) positions) at ``times_ns``: byte for byte what protobuf writes, the poses as
    one array of fixed 33-byte entries instead of two attribute sets per pose in Python. A sample with a
    coordinate of exactly 0 (which proto3 leaves out, changing the entry's length) goes through protobuf."""
    from foxglove_schemas_protobuf.PosesInFrame_pb2 import PosesInFrame

    coords = np.ascontiguousarray(xy, dtype="<f8")
    entries = np.tile(_POSE_ENTRY, (*coords.shape[:2], 1))
    raw = coords.view(np.uint8).reshape(*coords.shape[:2], 16)
    entries[..., 5:13], entries[..., 14:22] = raw[..., :8], raw[..., 8:]
    has_zero = (coords == 0.0).any(axis=(1, 2))
    header = PosesInFrame(frame_id="world")
    out = []
    for k, ns in enumerate(times_ns):
        header.timestamp.seconds, header.timestamp.nanos = ns // 1_000_000_000, ns % 1_000_000_000
        if not has_zero[k]:
            out.append(header.SerializeToString() + entries[k].tobytes())  # fields 1, 2, then 3: in order
            continue
        msg = PosesInFrame(frame_id="world", timestamp=header.timestamp)
        for x, y in coords[k].tolist():
            pose = msg.poses.add()
            pose.position.x, pose.position.y, pose.orientation.w = x, y, 1.0
        out.append(msg.SerializeToString())
    return out


def _write_poses(writer: _InLogTimeOrder, ch: _Channels, cfg: Config, trace, dt_ns: int) -> None:
    from foxglove_schemas_protobuf.PosesInFrame_pb2 import PosesInFrame

    channels = (ch.protobuf("/robots/pose", PosesInFrame), ch.protobuf("/targets/pose", PosesInFrame))
    samples = list(range(0, trace.weight.shape[0], cfg.record.pose_every))
    times = [t * dt_ns for t in samples]
    for channel, xy in zip(channels, (trace.robot_xy, trace.target_xy), strict=True):
        for t, ns, data in zip(samples, times, pose_messages(xy[samples], times), strict=True):
            writer.add_message(channel, ns, data, ns, sequence=t)


def _event_blocks(event_steps: np.ndarray, steps: int, block: int):
    """(first, last, lo, hi) for each block of ``block`` steps holding events ``lo:hi`` (sorted steps)."""
    edges = np.searchsorted(event_steps, np.arange(0, steps + block, block))
    for b, first in enumerate(range(0, steps, block)):
        if edges[b + 1] > edges[b]:
            yield first, min(first + block, steps), edges[b], edges[b + 1]


FEW_EVENTS = 400
"""a block of this many events or fewer is filled through protobuf itself, where numpy's cost per call
outweighs the work (measured, weights / decisions blocks: 50 events 8 / 25 us that way against 29 / 114 us
through encode_block; 500 events 42 / 175 against 37 / 138; 10000 events 786 / 4223 against 217 / 1138)"""


def _write_columns(
    writer: _InLogTimeOrder, channel: int, name: str, first: int, last: int, dt_ns: int, **columns
) -> None:
    """One event block: scalars and numpy columns; a long block encoded at once (``encode_block``), a short
    one through protobuf, which gives the same bytes."""
    if max(len(v) for v in columns.values() if isinstance(v, np.ndarray)) > FEW_EVENTS:
        data = encode_block(name, first_step=first, n_steps=last - first, **columns)
    else:
        msg = message_class(name)(first_step=first, n_steps=last - first)
        for field, value in columns.items():
            if isinstance(value, np.ndarray):
                getattr(msg, field).extend(value.tolist())
            else:
                setattr(msg, field, value)
        data = msg.SerializeToString()
    writer.add_message(channel, first * dt_ns, data, first * dt_ns, sequence=first)


def _write_weights(writer: _InLogTimeOrder, ch: _Channels, cfg: Config, trace, dt_ns: int) -> None:
    name = TOPICS["/robots/weight"]
    channel = ch.protobuf("/robots/weight", message_class(name))
    w = trace.weight
    changed = np.ones_like(w, dtype=bool)
    changed[1:] = w[1:] != w[:-1]
    steps, robots = np.nonzero(changed)
    values = w[steps, robots]
    for first, last, lo, hi in _event_blocks(steps, w.shape[0], cfg.record.block_steps):
        _write_columns(
            writer,
            channel,
            name,
            first,
            last,
            dt_ns,
            step=steps[lo:hi],
            robot=robots[lo:hi],
            weight=values[lo:hi],
        )


def _write_decisions(
    writer: _InLogTimeOrder, ch: _Channels, cfg: Config, decisions: np.ndarray, dt_ns: int
) -> None:
    dec_name, rew_name = TOPICS["/robots/decision"], TOPICS["/robots/reward"]
    dec_channel = ch.protobuf("/robots/decision", message_class(dec_name))
    rew_channel = ch.protobuf("/robots/reward", message_class(rew_name))
    col = DECISION_COLUMN
    cap_r = cfg.learn.max_robots_state
    steps = decisions[:, col["step"]].astype(np.int64)
    # the columns after the fields: the Q row of the learner's new state, or a velocity policy's action
    velocity = velocity_policy(cfg)
    n_actions = 0 if velocity else decisions.shape[1] - N_DECISION_FIELDS
    for first, last, lo, hi in _event_blocks(steps, cfg.steps, cfg.record.block_steps):
        rows = decisions[lo:hi]
        ints = {
            name: rows[:, col[name]].astype(np.int64)
            for name in ("step", "robot", "prev_state", "state", "action")
        }
        flags = {name: rows[:, col[name]] != 0 for name in ("explored", "frozen", "froze_prev")}
        state_targets, state_robots = state_counts(ints["state"], cap_r)
        _write_columns(
            writer, dec_channel, dec_name, first, last, dt_ns,
            n_actions=n_actions, **ints, state_targets=state_targets, state_robots=state_robots,
            weight=rows[:, col["weight"]], **{"velocity" if velocity else "q": rows[:, N_DECISION_FIELDS:].ravel()},
            **flags,
        )  # fmt: skip
        upd = rows[rows[:, col["prev_state"]] >= 0]
        if len(upd):
            terms = {k: upd[:, col[f"reward_{k}"]] for k in ("tt", "nr", "sc", "wt")}
            _write_columns(
                writer, rew_channel, rew_name, first, last, dt_ns,
                step=upd[:, col["step"]].astype(np.int64), robot=upd[:, col["robot"]].astype(np.int64),
                state=upd[:, col["prev_state"]].astype(np.int64), **terms, total=upd[:, col["reward"]],
            )  # fmt: skip
