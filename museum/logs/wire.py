"""The protobuf wire form of museum's block messages (``museum.logs.schemas.MESSAGES``), both ways, from
and to numpy columns: byte for byte what the protobuf library writes, and the same values it reads.

The protobuf library builds a Python object per value and a container per column: on a learning log's
tens of thousands of events that cost more than the rest of writing it, and reading the columns back
into numpy cost as much again. Decoding takes only the form the encoder (and protobuf) writes -- known
fields, each once, columns packed -- and returns None for anything else, which the reader then hands to
protobuf itself: the same values, or protobuf's own error.
"""

from __future__ import annotations

import struct
from functools import cache

import numpy as np

from museum.logs.schemas import MESSAGES

_WIRE_VARINT, _WIRE_64, _WIRE_LENGTH = 0, 1, 2
_PACKED_DTYPES = {"float": "<f4", "double": "<f8", "bool": "u1"}
"""the packed columns whose wire form is their values' little-endian bytes"""


_VARINT_LIMITS = np.array([1 << (7 * k) for k in range(1, 10)], dtype=np.uint64)
"""the smallest value of 2, 3, ... 10 varint bytes"""


def _varints(values: np.ndarray) -> bytes:
    """Protobuf varints of non-negative integers below 2**64 (an int32's negative value is its 64-bit
    two's complement: ten bytes), all at once: seven bits a byte, low bits first, the top bit set on every
    byte but a value's last."""
    v = values.astype(np.uint64)
    if not len(v) or v.max() < 0x80:
        return v.astype(np.uint8).tobytes()
    n = 1 + np.searchsorted(_VARINT_LIMITS, v, side="right")
    if (width := int(n[0])) == n.min() == n.max():  # one length for all (a block's steps, mostly)
        out = np.empty((len(v), width), np.uint8)
        for j in range(width):
            more = 0x80 if j < width - 1 else 0
            out[:, j] = (v >> np.uint64(7 * j) & np.uint64(0x7F)).astype(np.uint8) | more
        return out.tobytes()
    out = np.empty(int(n.sum()), np.uint8)
    at = np.cumsum(n) - n  # where each value's next byte goes
    for j in range(int(n.max())):  # byte j of the values that have one
        if j and not (longer := n > j).all():
            v, n, at = v[longer], n[longer], at[longer]
        low = (v & np.uint64(0x7F)).astype(np.uint8)
        low[n > j + 1] |= 0x80
        out[at] = low
        v, at = v >> np.uint64(7), at + 1
    return out.tobytes()


def _varint(value: int) -> bytes:
    """One protobuf varint of a non-negative int (keys, lengths, scalars)."""
    out = bytearray()
    while value >= 0x80:
        out.append(value & 0x7F | 0x80)
        value >>= 7
    out.append(value)
    return bytes(out)


def _wire_type(kind: str) -> int:
    if kind.startswith("repeated ") or kind == "bytes":
        return _WIRE_LENGTH
    return _WIRE_64 if kind == "double" else _WIRE_VARINT


@cache
def _fields(name: str) -> tuple[tuple[str, str, bytes], ...]:
    """(field, type, key) for each field of ``name``, in field-number order."""
    return tuple(
        (field, kind, _varint(number << 3 | _wire_type(kind)))
        for number, (field, kind) in enumerate(MESSAGES[name], start=1)
    )


def encode_block(name: str, **values) -> bytes:
    """The serialized protobuf of block ``name`` (``museum.logs.schemas.MESSAGES``), byte for byte what
    ``message_class(name)(**values).SerializeToString()`` gives, built from numpy arrays without a Python
    object per value and without copying the state's bytes into a message and out again: filling repeated
    fields through protobuf cost more than the rest of a learning log. A ``bytes`` field takes any
    contiguous buffer (a numpy array of its dtype). Proto3: a scalar of 0 and an empty field are left out;
    columns are packed."""
    out = []
    for field, kind, key in _fields(name):
        value = values.get(field)
        if value is None:
            continue
        if kind == "uint32":
            if value:
                out += [key, _varint(int(value))]
        elif kind == "double":
            packed = struct.pack("<d", value)
            if packed != bytes(8):  # proto3 leaves out +0.0 only
                out += [key, packed]
        elif kind == "bytes":
            payload = memoryview(value)
            if payload.nbytes:
                out += [key, _varint(payload.nbytes), payload.cast("B")]
        else:
            column = np.asarray(value)
            if not len(column):
                continue
            element = kind.removeprefix("repeated ")
            if element in _PACKED_DTYPES:
                payload = column.astype(_PACKED_DTYPES[element]).tobytes()
            elif element in ("uint32", "int32"):
                payload = _varints(column.astype(np.int64).astype(np.uint64))
            else:
                raise TypeError(f"encode_block cannot write {field}: {kind}")
            out += [key, _varint(len(payload)), payload]
    return b"".join(out)


_INTEGERS = {"uint32": np.uint32, "int32": np.int32}
_UINT32 = 0xFFFF_FFFF


class _Unusual(Exception):
    """Bytes in a form the encoder does not write (an unknown or repeated field, an unpacked column, a
    truncated or overlong varint): protobuf itself reads them, or rejects them with its own error."""


def _varint_at(data: bytes, pos: int) -> tuple[int, int]:
    """The varint of ``data`` at ``pos``, and the position after it."""
    value = shift = 0
    while shift < 64:
        if pos >= len(data):
            raise _Unusual
        byte = data[pos]
        pos += 1
        value |= (byte & 0x7F) << shift
        if byte < 0x80:
            return value, pos
        shift += 7
    raise _Unusual


@cache
def _fields_by_key(name: str) -> dict[int, tuple[str, str]]:
    """The key (field number and wire type) of each field of ``name`` as its encoder writes it."""
    return {_varint_at(key, 0)[0]: (field, kind) for field, kind, key in _fields(name)}


def _split(name: str, data: bytes) -> tuple[dict, dict[str, memoryview]]:
    """One block's scalars and the raw payload of each of its columns. A key or length below 128 is its
    one byte (every key of museum's messages is), read without the general varint loop."""
    fields = _fields_by_key(name)
    scalars: dict = {}
    payloads: dict[str, memoryview] = {}
    view = memoryview(data)
    pos, end = 0, len(data)
    while pos < end:
        key = data[pos]
        key, pos = (key, pos + 1) if key < 0x80 else _varint_at(data, pos)
        field, kind = fields.get(key, ("", ""))
        if not field or field in scalars or field in payloads:
            raise _Unusual
        if key & 7 == _WIRE_LENGTH:
            length, pos = _varint_at(data, pos)
            if pos + length > end:
                raise _Unusual
            payloads[field] = view[pos : pos + length]
            pos += length
        elif kind == "double":
            if pos + 8 > end:
                raise _Unusual
            scalars[field] = struct.unpack_from("<d", data, pos)[0]
            pos += 8
        else:
            value, pos = _varint_at(data, pos)
            scalars[field] = value & _UINT32
    return scalars, payloads


def decode_varints(payload: bytes | bytearray | memoryview) -> np.ndarray:
    """The packed varints of ``payload`` as uint64, all at once: each value's first byte, then its second
    for the values that have one, and so on; seven bits a byte, low bits first."""
    data = np.frombuffer(payload, np.uint8)
    more = data >= 0x80
    if not more.any():
        return data.astype(np.uint64)
    if more[-1]:
        raise _Unusual  # the last varint runs past its field
    ends = np.flatnonzero(~more)
    starts = np.empty_like(ends)
    starts[0], starts[1:] = 0, ends[:-1] + 1
    extra = ends - starts  # bytes after each value's first
    if extra.max() > 9 or (data[ends[extra == 9]] > 1).any():
        raise _Unusual  # past 64 bits
    values = (data[starts] & 0x7F).astype(np.uint64)
    for j in range(1, int(extra.max()) + 1):
        longer = extra >= j
        at = slice(None) if longer.all() else np.flatnonzero(longer)
        values[at] |= (data[starts[at] + j] & 0x7F).astype(np.uint64) << np.uint64(7 * j)
    return values


def _column(kind: str, parts: list[memoryview]) -> np.ndarray:
    """One packed column of element type ``kind``, its blocks' payloads ``parts`` in order, as protobuf
    reads it (integers truncated to 32 bits). Each part must be whole on its own: a varint must not run
    on into the next block's payload, nor a float straddle two."""
    if kind in ("float", "double"):
        dtype = np.dtype(_PACKED_DTYPES[kind])
        if any(part.nbytes % dtype.itemsize for part in parts):
            raise _Unusual
        return np.frombuffer(bytearray().join(parts), dtype).astype(dtype.newbyteorder("="))
    if any(part.nbytes and part[-1] >= 0x80 for part in parts):
        raise _Unusual  # a varint runs past its block's field
    values = decode_varints(bytearray().join(parts))
    if kind == "bool":
        return values != 0
    if kind == "int32":
        return values.view(np.int64).astype(np.int32)
    return values.astype(_INTEGERS[kind])


def decode_blocks(name: str, blocks: list[bytes]) -> dict[str, np.ndarray] | None:
    """The columns of the blocks ``blocks`` of message ``name``, in the order of their ``first_step``
    (stable), each as one array (``q`` as one row of ``n_actions`` per event) -- what protobuf parses,
    column by column; None when some block is in a form this decoder does not read (``_Unusual``)."""
    try:
        split = sorted((_split(name, data) for data in blocks), key=lambda b: b[0].get("first_step", 0))
        columns = {}
        for field, kind in MESSAGES[name]:
            if kind.startswith("repeated "):
                parts = [p[field] for _, p in split if field in p]
                columns[field] = _column(kind.removeprefix("repeated "), parts)
        if "q" in columns:
            widths = {s.get("n_actions", 0) for s, _ in split}
            if len(widths) != 1:
                raise _Unusual
            columns["q"] = columns["q"].reshape(len(columns["step"]), widths.pop())
    except _Unusual:
        return None
    return columns
