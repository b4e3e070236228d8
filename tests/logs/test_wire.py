"""The block messages' wire form read back: ``museum.logs.wire.decode_blocks`` gives protobuf's own values,
column by column, dtype by dtype, and leaves every form it does not read to protobuf."""

import numpy as np
import pytest

from museum.logs.reader import _event_columns, protobuf_columns
from museum.logs.schemas import EVENT_TOPICS, TOPICS, message_class
from museum.logs.wire import _varint, decode_blocks, decode_varints
from tests.conftest import protobuf_block, random_block_values

EVENT_MESSAGES = [TOPICS[t] for t in EVENT_TOPICS]


def random_block(name: str, events: int, first_step: int, rng) -> bytes:
    """A block as the protobuf library serializes it (``tests.conftest.random_block_values``)."""
    return protobuf_block(name, random_block_values(name, events, first_step, rng))


def assert_same_columns(got: dict, expected: dict) -> None:
    assert got.keys() == expected.keys()
    for field, values in expected.items():
        assert got[field].dtype == values.dtype, field
        assert got[field].shape == values.shape, field
        np.testing.assert_array_equal(got[field], values, err_msg=field)  # NaN equals NaN here


@pytest.mark.parametrize("name", EVENT_MESSAGES)
@pytest.mark.parametrize("sizes", [(1,), (7, 0, 450), (200, 3, 1, 20)])
def test_blocks_decode_to_protobufs_own_columns(name, sizes):
    """Several blocks, written out of step order (they are sorted by ``first_step``, stably), of 0 to 450
    events: the same values and dtypes as protobuf's parse, column by column."""
    rng = np.random.default_rng(sum(sizes))
    firsts = [5000, 0, 17000, 1000][: len(sizes)]
    blocks = [random_block(name, n, first, rng) for n, first in zip(sizes, firsts, strict=True)]
    got = decode_blocks(name, blocks)
    assert got is not None
    assert_same_columns(got, protobuf_columns(name, blocks))


def test_varints_of_every_length_decode_exactly():
    """Every length from one byte to ten (a negative int32 as protobuf writes it), beside each other."""
    values = [0, 1, 127, 128, 2**14 - 1, 2**14, 2**21, 2**28, 2**35, 2**42, 2**49, 2**56, 2**63, 2**64 - 1]
    payload = b"".join(_varint(v) for v in values)
    np.testing.assert_array_equal(decode_varints(payload), np.array(values, dtype=np.uint64))
    assert decode_varints(b"").shape == (0,)


def _key(number: int, wire: int) -> bytes:
    return _varint(number << 3 | wire)


UNUSUAL = {
    # museum.RobotWeightChanges: first_step 1, n_steps 2, step 3, robot 4, weight 5
    # step unpacked: one varint per value, a valid protobuf form the encoder never writes
    "unpacked column": _key(1, 0) + _varint(10) + _key(3, 0) + _varint(12) + _key(3, 0) + _varint(13),
    # the same packed column in two parts: protobuf concatenates them
    "column in two parts": _key(3, 2) + b"\x01\x05" + _key(3, 2) + b"\x02\x06\x07",
    "unknown field": _key(3, 2) + b"\x01\x05" + _key(15, 0) + b"\x01",
    "scalar twice": _key(1, 0) + b"\x01" + _key(1, 0) + b"\x02" + _key(3, 2) + b"\x01\x05",
}
BROKEN = {
    "truncated varint in a column": _key(3, 2) + b"\x02\x85\x86",
    "column past the end": _key(3, 2) + b"\x05\x01",
    "truncated key": b"\x80",
    "varint past 64 bits": _key(3, 2) + b"\x0b" + b"\xff" * 10 + b"\x01",
}


@pytest.mark.parametrize("case", UNUSUAL)
def test_other_valid_forms_go_to_protobuf_and_read_the_same(case):
    """A form the encoder does not write is not decoded here (None), and the reader's columns are then
    protobuf's."""
    name = "museum.RobotWeightChanges"
    blocks = [UNUSUAL[case]]
    assert decode_blocks(name, blocks) is None
    assert_same_columns(_event_columns(name, blocks), protobuf_columns(name, blocks))


@pytest.mark.parametrize("case", BROKEN)
def test_broken_blocks_go_to_protobuf_and_fail_there(case):
    """Bytes protobuf rejects are not decoded into something here: they fail in protobuf, as before."""
    from google.protobuf.message import DecodeError

    name = "museum.RobotWeightChanges"
    assert decode_blocks(name, [BROKEN[case]]) is None
    with pytest.raises(DecodeError):
        _event_columns(name, [BROKEN[case]])


SPLIT_ACROSS_BLOCKS = {
    # a column's last varint unfinished in the first block: joined, the next block's bytes would end it
    "varint": (
        _key(1, 0) + b"\x00" + _key(3, 2) + b"\x02\x05\x85",
        _key(1, 0) + b"\x01" + _key(3, 2) + b"\x01\x06",
    ),
    # weight (float) payloads of 3 and 5 bytes: 8 bytes joined, two floats that straddle the blocks
    "float": (
        _key(1, 0) + b"\x00" + _key(5, 2) + b"\x03abc",
        _key(1, 0) + b"\x01" + _key(5, 2) + b"\x05defgh",
    ),
}


@pytest.mark.parametrize("case", SPLIT_ACROSS_BLOCKS)
def test_a_value_broken_across_two_blocks_is_not_joined_into_one(case):
    """Each block's columns must be whole on their own, as protobuf parses each block alone."""
    from google.protobuf.message import DecodeError

    name = "museum.RobotWeightChanges"
    blocks = list(SPLIT_ACROSS_BLOCKS[case])
    assert all(decode_blocks(name, [b]) is None for b in blocks[:1])
    assert decode_blocks(name, blocks) is None
    with pytest.raises(DecodeError):
        _event_columns(name, blocks)


def test_a_log_with_an_unusual_block_reads_as_protobuf_reads_it(tmp_path):
    """Through the whole reader: a log whose weight block some other writer wrote unpacked gives the
    events protobuf reads."""
    from mcap.writer import Writer
    from mcap_protobuf.schema import register_schema

    from museum.logs.reader import read_events

    name = "museum.RobotWeightChanges"
    path = tmp_path / "other_writer.mcap"
    with open(path, "wb") as stream:
        w = Writer(stream)
        w.start(profile="museum", library="another")
        w.add_metadata("episode", {"index": "0"})
        weights = w.register_channel("/robots/weight", "protobuf", register_schema(w, message_class(name)))
        summary = w.register_channel("/episode/summary", "json", w.register_schema("s", "jsonschema", b"{}"))
        w.add_message(weights, 0, UNUSUAL["unpacked column"], 0)
        w.add_message(summary, 0, b'{"episode": 0}', 0)
        w.finish()
    events = read_events(path).events["/robots/weight"]
    assert_same_columns(events, protobuf_columns(name, [UNUSUAL["unpacked column"]]))
    np.testing.assert_array_equal(events["step"], [12, 13])
