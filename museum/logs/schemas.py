"""Schemas of every channel in an episode log.

The block channels are protobuf messages of package ``museum``, built here from descriptors (so no
generated code is needed; the descriptor is embedded in each MCAP file, so any reader can decode them):
- ``museum.WorldStateBlock`` on ``/world/state``: every step of a block of ``record.block_steps`` steps,
  as packed little-endian bytes (dtype and shape in each field's name and comment);
- ``museum.RobotWeightChanges``, ``museum.Decisions``, ``museum.Rewards``: every event of a block as
  packed repeated columns, one entry per event in step order. One message per event would cost more
  than the simulation itself (tens of thousands of weight changes per episode under per-step decay),
  and JSON spends most of its time printing floats.
Poses use Foxglove's well-known ``foxglove.PosesInFrame``; the one summary message is JSON.
"""

from __future__ import annotations

from functools import cache

from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

WORLD_STATE = "museum.WorldStateBlock"

_BLOCK = (("first_step", "uint32"), ("n_steps", "uint32"))  # every block message starts with these

# message name -> ((field, type), ...); "repeated X" is a packed column with one entry per event
MESSAGES: dict[str, tuple[tuple[str, str], ...]] = {
    WORLD_STATE: (
        *_BLOCK,
        ("n_robots", "uint32"),
        ("n_targets", "uint32"),
        ("dt", "double"),  # s per step
        ("robot_xy_f32", "bytes"),  # float32 (n_steps, n_robots, 2), m, at the start of each step
        ("target_xy_f32", "bytes"),  # float32 (n_steps, n_targets, 2), m
        # uint32 (n_steps, n_robots, ceil(n_targets / 32)): bit j % 32 of word j // 32 set = robot observes
        # target j (one word up to 32 targets: the layout of the logs written before there were words)
        ("observed_u32", "bytes"),
        ("weight_f32", "bytes"),  # float32 (n_steps, n_robots): attraction weight used in the step
        ("state_u8", "bytes"),  # uint8 (n_steps, n_robots): learning state index
    ),
    "museum.RobotWeightChanges": (
        *_BLOCK,
        ("step", "repeated uint32"),
        ("robot", "repeated uint32"),
        ("weight", "repeated float"),  # the new weight, from this step on
    ),
    "museum.Decisions": (
        *_BLOCK,
        ("n_actions", "uint32"),
        ("step", "repeated uint32"),
        ("robot", "repeated uint32"),
        ("prev_state", "repeated int32"),  # state whose Q was updated; -1 at the first decision
        ("state", "repeated uint32"),  # state index = state_targets * (max_robots_state + 1) + state_robots
        ("state_targets", "repeated uint32"),
        ("state_robots", "repeated uint32"),
        ("action", "repeated uint32"),
        ("weight", "repeated double"),
        ("q", "repeated double"),  # (events, n_actions) row-major: Q(state, .) at the selection
        ("explored", "repeated bool"),  # the noise changed the choice away from the greedy action
        ("frozen", "repeated bool"),  # the state is frozen (greedy from now on)
        ("froze_prev", "repeated bool"),  # this update froze prev_state
        # (events, 2) row-major: an outside velocity policy's action (mode=policy, action_type=velocity), in
        # units of the robot's top speed; empty for every other mode
        ("velocity", "repeated double"),
    ),
    "museum.Rewards": (
        *_BLOCK,
        ("step", "repeated uint32"),
        ("robot", "repeated uint32"),
        ("state", "repeated uint32"),  # the state whose interval ended here
        ("tt", "repeated double"),
        ("nr", "repeated double"),
        ("sc", "repeated double"),
        ("wt", "repeated double"),
        ("total", "repeated double"),
    ),
}


@cache
def message_class(name: str):
    """The protobuf message class of ``name`` (one of MESSAGES)."""
    types = descriptor_pb2.FieldDescriptorProto
    kinds = {
        "uint32": types.TYPE_UINT32,
        "int32": types.TYPE_INT32,
        "double": types.TYPE_DOUBLE,
        "float": types.TYPE_FLOAT,
        "bool": types.TYPE_BOOL,
        "bytes": types.TYPE_BYTES,
    }
    short = name.split(".")[1]
    fd = descriptor_pb2.FileDescriptorProto(name=f"museum/{short}.proto", package="museum", syntax="proto3")
    msg = fd.message_type.add(name=short)
    for number, (field, kind) in enumerate(MESSAGES[name], start=1):
        repeated = kind.startswith("repeated ")
        msg.field.add(
            name=field,
            number=number,
            type=kinds[kind.removeprefix("repeated ")],
            label=types.LABEL_REPEATED if repeated else types.LABEL_OPTIONAL,
        )
    pool = descriptor_pool.DescriptorPool()
    pool.Add(fd)
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(name))


def world_state_class():
    """The protobuf message class of ``museum.WorldStateBlock``."""
    return message_class(WORLD_STATE)


SUMMARY_SCHEMA = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": "museum.EpisodeSummary",
    "type": "object",
    "properties": {
        "episode": {"type": "integer"},
        "seed": {"type": "integer"},
        "steps": {"type": "integer"},
        "row": {"type": "object", "description": "the job's row: identifying config fields and metrics"},
        "config_hash": {"type": "string", "description": "hash of 'identity' (museum.config.identity_hash)"},
        "identity": {
            "type": "object",
            "description": "every config field that fixes this episode's log, flat (museum.config.identity)",
        },
    },
    "required": ["episode", "seed", "steps", "row", "config_hash", "identity"],
}

# topic -> schema name, for every topic an episode log has (learn-only topics listed below)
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
EVENT_TOPICS = ("/robots/weight", "/robots/decision", "/robots/reward")
FULL_RATE_TOPICS = ("/world/state", "/robots/pose", "/targets/pose")
"""the heavy channels, which the writer keeps in chunks apart from the light ones"""
LIGHT_TOPICS = ("/episode/summary", *EVENT_TOPICS)
"""what the analysis reads (``museum.logs.reader.read_events``), in chunks of their own"""
