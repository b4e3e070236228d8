"""Schemas of every channel in an episode log.

``/world/state`` is a protobuf message, ``museum.WorldStateBlock``, built here from a descriptor so no
generated code is needed; its arrays are packed little-endian bytes (dtype and shape in each field's
name and in the comments below), which keeps a block of 500 steps one cheap message. The sparse event
channels use JSON with a JSON Schema. Poses use Foxglove's well-known ``foxglove.PosesInFrame``.
"""

from __future__ import annotations

from functools import cache

from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

WORLD_STATE = "museum.WorldStateBlock"

# (name, number, type): every field of WorldStateBlock
_WORLD_FIELDS = (
    ("first_step", 1, "uint32"),  # step index of the first row
    ("n_steps", 2, "uint32"),  # rows in this block
    ("n_robots", 3, "uint32"),
    ("n_targets", 4, "uint32"),
    ("dt", 5, "double"),  # s per step
    ("robot_xy_f32", 6, "bytes"),  # float32 (n_steps, n_robots, 2), m, at the start of each step
    ("target_xy_f32", 7, "bytes"),  # float32 (n_steps, n_targets, 2), m
    ("observed_u32", 8, "bytes"),  # uint32 (n_steps, n_robots): bit j set = robot observes target j
    ("weight_f32", 9, "bytes"),  # float32 (n_steps, n_robots): attraction weight used in the step
    ("state_u8", 10, "bytes"),  # uint8 (n_steps, n_robots): learning state index
)


@cache
def world_state_class():
    """The protobuf message class of ``museum.WorldStateBlock``."""
    types = descriptor_pb2.FieldDescriptorProto
    kinds = {"uint32": types.TYPE_UINT32, "double": types.TYPE_DOUBLE, "bytes": types.TYPE_BYTES}
    fd = descriptor_pb2.FileDescriptorProto(
        name="museum/world_state.proto", package="museum", syntax="proto3"
    )
    msg = fd.message_type.add(name="WorldStateBlock")
    for name, number, kind in _WORLD_FIELDS:
        msg.field.add(name=name, number=number, type=kinds[kind], label=types.LABEL_OPTIONAL)
    pool = descriptor_pool.DescriptorPool()
    pool.Add(fd)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(WORLD_STATE))


def _object(properties: dict, required: list[str] | None = None, title: str = "") -> dict:
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": title,
        "type": "object",
        "properties": properties,
        "required": required or list(properties),
    }


_num = {"type": "number"}
_int = {"type": "integer"}


def _columns(columns: dict, title: str) -> dict:
    """A block of events as columns: every array has one entry per event, in step order."""
    props = {"first_step": _int, "n_steps": _int}
    props.update({name: {"type": "array", "items": item} for name, item in columns.items()})
    return _object(props, title=title)


_bool = {"type": "boolean"}
_q = {"type": "array", "items": _num}

# The event channels carry one message per block of record.block_steps steps (log time = its first
# step), holding every event of the block as columns: one message per event would cost more than the
# simulation itself (tens of thousands of weight changes per episode under per-step decay).
JSON_SCHEMAS: dict[str, dict] = {
    "museum.RobotWeightChanges": _columns(
        {"step": _int, "robot": _int, "weight": _num}, "museum.RobotWeightChanges"
    ),
    "museum.Decisions": _columns(
        {
            "step": _int,
            "robot": _int,
            "prev_state": _int,
            "state": _int,
            "state_targets": _int,
            "state_robots": _int,
            "action": _int,
            "weight": _num,
            "q": _q,
            "explored": _bool,
            "frozen": _bool,
            "froze_prev": _bool,
        },
        "museum.Decisions",
    ),
    "museum.Rewards": _columns(
        {
            "step": _int,
            "robot": _int,
            "state": _int,
            "tt": _num,
            "nr": _num,
            "sc": _num,
            "wt": _num,
            "total": _num,
        },
        "museum.Rewards",
    ),
    "museum.EpisodeSummary": _object(
        {"episode": _int, "seed": _int, "steps": _int, "row": {"type": "object"}},
        title="museum.EpisodeSummary",
    ),
}

# topic -> schema name, for every topic an episode log has (learn-only topics marked by the writer)
TOPICS = {
    "/world/state": WORLD_STATE,
    "/robots/pose": "foxglove.PosesInFrame",
    "/targets/pose": "foxglove.PosesInFrame",
    "/robots/weight": "museum.RobotWeightChanges",
    "/robots/decision": "museum.Decisions",
    "/robots/reward": "museum.Rewards",
    "/episode/summary": "museum.EpisodeSummary",
}
LEARN_ONLY_TOPICS = ("/robots/decision", "/robots/reward")
