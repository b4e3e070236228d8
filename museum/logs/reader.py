"""Read an episode log back into numpy arrays and pandas frames; validates CRCs, executes nothing.

Every failure (truncated, corrupt, not an MCAP file, not one of ours) raises ``LogError`` naming the file.
"""

from __future__ import annotations

import functools
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from museum.logs.schemas import (
    EVENT_TOPICS,
    LIGHT_TOPICS,
    TOPICS,
    WORLD_STATE,
    message_class,
    world_state_class,
)
from museum.logs.wire import decode_blocks
from museum.model.kernel_data import VELOCITY_COLUMNS
from museum.model.metrics import mask_words


class LogError(ValueError):
    """An episode log cannot be read; the message names the file and why."""


@dataclass
class EpisodeLog:
    """Everything in one episode log."""

    path: Path
    robot_xy: np.ndarray  # (steps, n_r, 2) float32
    target_xy: np.ndarray  # (steps, n_t, 2) float32
    observed: np.ndarray  # (steps, n_r, words) uint32 bit masks (museum.model.metrics.mask_words)
    weight: np.ndarray  # (steps, n_r) float32
    state: np.ndarray  # (steps, n_r) uint8
    dt: float
    summary: dict
    config_yaml: str
    episode_meta: dict
    decisions: pd.DataFrame = field(default_factory=pd.DataFrame)
    rewards: pd.DataFrame = field(default_factory=pd.DataFrame)
    weights: pd.DataFrame = field(default_factory=pd.DataFrame)
    topics: dict[str, str] = field(default_factory=dict)  # topic -> schema name
    pose_messages: int = 0


def _columns(msg) -> dict:
    """The repeated fields of an event block as arrays (``q`` as one row per event)."""
    cols = {f.name: np.array(getattr(msg, f.name)) for f in msg.DESCRIPTOR.fields if f.is_repeated}
    if "q" in cols:
        cols["q"] = cols["q"].reshape(len(cols["step"]), msg.n_actions)
    return cols


def _open(path: Path):
    from mcap.reader import make_reader

    try:
        stream = open(path, "rb")
    except OSError as err:
        raise LogError(f"{path}: cannot be opened ({err.strerror or err})") from err
    try:
        return stream, make_reader(stream, validate_crcs=True)
    except Exception as err:
        stream.close()
        raise LogError(f"{path}: not a readable MCAP file ({err})") from err


def _fail(path: Path, err: Exception) -> LogError:
    return LogError(f"{path}: truncated or corrupt episode log ({type(err).__name__}: {err})")


MCAP_MAGIC = b"\x89MCAP0\r\n"


def log_profile(path: str | Path) -> str | None:
    """The profile in an MCAP file's header ('museum' for ours), read from its first bytes -- so it works
    on a truncated file too; None when the file is not MCAP at all."""
    try:
        with open(path, "rb") as stream:
            head = stream.read(8 + 1 + 8 + 4 + 256)
    except OSError:
        return None
    if not head.startswith(MCAP_MAGIC) or len(head) < 21 or head[8] != 0x01:  # 0x01: the Header record
        return None
    size = int.from_bytes(head[17:21], "little")
    return head[21 : 21 + size].decode("utf-8", "replace")


def read_summary(path: str | Path) -> dict:
    """The /episode/summary message of a log (reads only that channel through the index)."""
    path = Path(path)
    stream, reader = _open(path)
    try:
        with stream:
            for _schema, _channel, message in reader.iter_messages(topics=["/episode/summary"]):
                return json.loads(message.data)
    except LogError:
        raise
    except Exception as err:
        raise _fail(path, err) from err
    raise LogError(f"{path}: no /episode/summary message; not a complete museum episode log")


@dataclass
class EpisodeEvents:
    """The light channels of an episode log: its summary, metadata and event blocks -- everything but the
    full-rate state and poses. ``events[topic]`` holds one numpy array per repeated field, in step order
    (``q`` as an (events, n_actions) array), decoded from ``blocks`` on first use: a row of a log that
    did not learn needs none of them."""

    path: Path
    summary: dict
    config_yaml: str
    episode_meta: dict
    topics: dict[str, str]  # topic -> schema name, of the channels read
    blocks: dict[str, list[bytes]] = field(repr=False)  # topic -> its event blocks as stored

    @functools.cached_property
    def events(self) -> dict[str, dict[str, np.ndarray]]:
        """Every event topic read, as columns; LogError when a block does not parse."""
        return _decoded(self.path, self.blocks)


def _decoded(path: Path, blocks: dict[str, list[bytes]]) -> dict[str, dict[str, np.ndarray]]:
    try:
        return {topic: _event_columns(TOPICS[topic], found) for topic, found in blocks.items() if found}
    except Exception as err:
        raise _fail(path, err) from err


def _read(path: Path, topics: tuple[str, ...] | None):
    """Header check, metadata, and every message of ``topics`` (None: all) through the chunk index; CRCs
    of every chunk read are checked. Returns (meta, summary, state blocks, event blocks per topic, topics,
    poses)."""
    stream, reader = _open(path)
    blocks: list = []
    events: dict[str, list[bytes]] = {topic: [] for topic in EVENT_TOPICS}
    summary = None
    seen: dict[str, str] = {}
    pose_messages = 0
    block_class = world_state_class()
    try:
        with stream:
            header = reader.get_header()
            if header.profile != "museum":
                raise LogError(
                    f"{path}: an MCAP file, but not a museum episode log (profile {header.profile!r})"
                )
            meta = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
            for schema, channel, message in reader.iter_messages(topics=topics, log_time_order=False):
                seen[channel.topic] = schema.name if schema else ""
                if channel.topic == "/world/state":
                    if schema.name != WORLD_STATE:
                        raise LogError(f"{path}: /world/state has schema {schema.name!r}, not {WORLD_STATE}")
                    blocks.append(block_class.FromString(message.data))
                elif channel.topic in EVENT_TOPICS:
                    if schema.name != TOPICS[channel.topic]:
                        raise LogError(
                            f"{path}: {channel.topic} has schema {schema.name!r}, not {TOPICS[channel.topic]}"
                        )
                    events[channel.topic].append(message.data)
                elif channel.topic == "/episode/summary":
                    summary = json.loads(message.data)
                elif channel.topic in ("/robots/pose", "/targets/pose"):
                    pose_messages += 1
    except LogError:
        raise
    except Exception as err:
        raise _fail(path, err) from err
    if summary is None or "episode" not in meta:
        raise LogError(f"{path}: incomplete museum episode log (no summary or metadata)")
    return meta, summary, blocks, events, seen, pose_messages


def protobuf_columns(name: str, blocks: list[bytes]) -> dict[str, np.ndarray]:
    """The columns of blocks ``blocks`` of message ``name`` as the protobuf library parses them, blocks in
    the order of their ``first_step`` (stable), each column concatenated."""
    parsed = sorted(map(message_class(name).FromString, blocks), key=lambda b: b.first_step)
    per_block = [_columns(b) for b in parsed]
    return {k: np.concatenate([b[k] for b in per_block]) for k in per_block[0]}


def _event_columns(name: str, blocks: list[bytes]) -> dict[str, np.ndarray]:
    """One topic's event blocks (messages ``name``) as one set of columns, in step order (stable: robot
    order is kept); decoded from the wire at once, or by protobuf where the wire form is not the usual."""
    cols = decode_blocks(name, blocks)
    if cols is None:
        cols = protobuf_columns(name, blocks)
    if "velocity" in cols:  # a velocity policy's actions, (events, 2); no column for every other mode
        if cols["velocity"].size:
            cols["velocity"] = cols["velocity"].reshape(len(cols["step"]), VELOCITY_COLUMNS)
        else:
            del cols["velocity"]
    if np.all(cols["step"][1:] >= cols["step"][:-1]):  # as the writer writes them
        return cols
    order = np.argsort(cols["step"], kind="stable")
    return {k: v[order] for k, v in cols.items()}


def read_events(path: str | Path, topics: tuple[str, ...] = LIGHT_TOPICS) -> EpisodeEvents:
    """The summary, metadata and events of a log, without its full-rate chunks: of every light channel, or
    of ``topics`` (which must include the summary). Raises LogError when what it reads is truncated,
    corrupt or not a museum log (CRCs here; an event block that does not parse, when ``events`` decodes
    it)."""
    path = Path(path)
    meta, summary, _, events, seen, _ = _read(path, topics)
    return EpisodeEvents(
        path=path,
        summary=summary,
        config_yaml=meta.get("config", {}).get("yaml", ""),
        episode_meta=meta["episode"],
        blocks=events,
        topics=seen,
    )


def _frame(columns: dict[str, np.ndarray] | None) -> pd.DataFrame:
    if not columns:
        return pd.DataFrame()
    return pd.DataFrame({k: list(v) if v.ndim > 1 else v for k, v in columns.items()})


def read_episode(path: str | Path) -> EpisodeLog:
    """Read a whole episode log. Raises LogError when it is truncated, corrupt or not a museum log."""
    path = Path(path)
    meta, summary, blocks, event_blocks, topics, pose_messages = _read(path, None)
    events = _decoded(path, event_blocks)
    if not blocks:
        if "/episode/summary" in topics and "/world/state" not in topics:
            episode = meta.get("episode", {}).get("index", "?")
            raise LogError(
                f"{path}: a log without the full-rate state (written with record.state=false, record=events); "
                f"its summary, events and poses are there. To see the episode step by step, run it again "
                f"with record=mcap: the same configuration, seed and episode index ({episode}) reproduce it bit "
                "for bit."
            )
        raise LogError(f"{path}: incomplete museum episode log (no state blocks)")
    blocks.sort(key=lambda b: b.first_step)
    n_r, n_t = blocks[0].n_robots, blocks[0].n_targets

    def cat(name: str, dtype: str, shape: tuple) -> np.ndarray:
        parts = [np.frombuffer(getattr(b, name), dtype=dtype).reshape((b.n_steps, *shape)) for b in blocks]
        return np.concatenate(parts)

    try:
        log = EpisodeLog(
            path=path,
            robot_xy=cat("robot_xy_f32", "<f4", (n_r, 2)),
            target_xy=cat("target_xy_f32", "<f4", (n_t, 2)),
            observed=cat("observed_u32", "<u4", (n_r, mask_words(n_t))),
            weight=cat("weight_f32", "<f4", (n_r,)),
            state=cat("state_u8", "u1", (n_r,)),
            dt=blocks[0].dt,
            summary=summary,
            config_yaml=meta.get("config", {}).get("yaml", ""),
            episode_meta=meta["episode"],
            decisions=_frame(events.get("/robots/decision")),
            rewards=_frame(events.get("/robots/reward")),
            weights=_frame(events.get("/robots/weight")),
            topics=topics,
            pose_messages=pose_messages,
        )
    except ValueError as err:
        raise LogError(f"{path}: /world/state blocks do not fit their declared shapes ({err})") from err
    if log.observed.shape[0] != summary.get("steps"):
        raise LogError(
            f"{path}: {log.observed.shape[0]} steps of state but the summary says {summary.get('steps')}"
        )
    return log


CHUNK_INDEX_OPCODE, FOOTER_BYTES = 0x08, 1 + 8 + 20 + len(MCAP_MAGIC)
"""an MCAP ChunkIndex record's opcode; the footer record (opcode, length, three fields) and the closing magic"""


def _layout(fd: int) -> tuple[int, int]:
    """(file size, where the summary section starts: 0 for none) from an MCAP file's footer; (0, 0) when
    the file does not end in one."""
    import os

    size = os.fstat(fd).st_size
    if size < FOOTER_BYTES + len(MCAP_MAGIC):
        return 0, 0
    footer = os.pread(fd, FOOTER_BYTES, size - FOOTER_BYTES)
    if footer[0] != 0x02 or footer[-len(MCAP_MAGIC) :] != MCAP_MAGIC:
        return 0, 0
    return size, int.from_bytes(footer[9:17], "little")


def log_fingerprint(path: str | Path) -> str | None:
    """A digest of what a log holds, read without decompressing anything: its summary section and footer
    (every chunk's offset and sizes, the statistics, the metadata index, the summary's CRC) and the CRC of
    every chunk's content, which the writer records in each chunk's header. Two logs of one size and time
    but other content differ here. None when the file is not a complete MCAP file with a summary."""
    import hashlib
    import os

    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return None
    try:
        size, summary_start = _layout(fd)
        if not 0 < summary_start < size - FOOTER_BYTES:
            return None
        summary = os.pread(fd, size - summary_start, summary_start)
        digest = hashlib.sha256(summary)
        at = 0
        while at + 9 <= len(summary) - FOOTER_BYTES:
            opcode, length = summary[at], int.from_bytes(summary[at + 1 : at + 9], "little")
            if opcode == CHUNK_INDEX_OPCODE:
                chunk_start = int.from_bytes(summary[at + 25 : at + 33], "little")
                digest.update(os.pread(fd, 4, chunk_start + 33))  # the chunk's uncompressed_crc
            at += 9 + length
        return digest.hexdigest()[:32]
    except OSError:
        return None
    finally:
        os.close(fd)


DATA_END_BYTES = 1 + 8 + 4
"""an MCAP DataEnd record: opcode 0x0F, its length, the CRC of the data section before it"""


def data_intact(path: str | Path) -> bool | None:
    """Whether every byte of a log's data section (its chunks) is as written: the CRC32 the writer
    recorded in the DataEnd record, against the bytes -- no decompression, about a millisecond a log.
    None when the log records no such CRC (written before logs did) or has no readable summary."""
    import os
    import zlib

    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return None
    try:
        size, end = _layout(fd)
        end = end or size - FOOTER_BYTES  # where the data section's DataEnd record ends
        if end < DATA_END_BYTES:
            return None
        data_end = os.pread(fd, DATA_END_BYTES, end - DATA_END_BYTES)
        if len(data_end) != DATA_END_BYTES or data_end[0] != 0x0F:
            return None
        want = int.from_bytes(data_end[9:13], "little")
        if want == 0:
            return None
        crc, at = 0, 0
        while at < end - DATA_END_BYTES:
            block = os.pread(fd, min(1 << 20, end - DATA_END_BYTES - at), at)
            if not block:
                return False
            crc = zlib.crc32(block, crc)
            at += len(block)
        return crc == want
    except OSError:
        return None
    finally:
        os.close(fd)
