"""The kernel's random streams (museum.model.pcg64) draw bit for bit what numpy's Generator(PCG64) draws."""

import numpy as np
import pytest
from numba import njit

from museum.model.kernel_data import stream_state
from museum.model.pcg64 import next_double, next_uint64, standard_normal, uniform, ziggurat_nor_r

DRAWS = 400_000
"""enough normals that both slow paths of the ziggurat run hundreds of times (tail: about 1 in 4000)"""


@njit(cache=False)
def normals(stream, n):
    out = np.empty(n)
    for k in range(n):
        out[k] = standard_normal(stream)
    return out


@njit(cache=False)
def mixed(stream, n):
    """normal, double, uniform and raw draws interleaved, as the kernel interleaves them on one stream."""
    out = np.empty(4 * n)
    raw = np.empty(n, dtype=np.uint64)
    for k in range(n):
        out[4 * k] = standard_normal(stream)
        out[4 * k + 1] = next_double(stream)
        out[4 * k + 2] = uniform(stream, -0.3, 0.7)
        raw[k] = next_uint64(stream)
        out[4 * k + 3] = uniform(stream, 0.0, 2.0)
    return out, raw


def bits(a: np.ndarray) -> np.ndarray:
    return np.asarray(a, dtype=np.float64).view(np.uint64)


@pytest.mark.parametrize("seed", [0, 1, 12345, 2**63 + 7])
def test_normals_are_numpys_bit_for_bit_and_leave_the_same_state(seed):
    rng = np.random.default_rng(seed)
    stream = stream_state(rng)
    ours = normals(stream, DRAWS)
    theirs = rng.standard_normal(DRAWS)
    assert np.array_equal(bits(ours), bits(theirs))
    assert np.array_equal(stream, stream_state(rng)), "the stream must end where numpy's generator ends"
    # the slow paths ran: draws beyond the ziggurat's base strip (|x| > ziggurat_nor_r) come from the tail
    assert (np.abs(ours) > ziggurat_nor_r).sum() > 20
    assert (ours == 0.0).sum() == (theirs == 0.0).sum()


def test_doubles_uniforms_and_raw_draws_interleaved_are_numpys():
    rng = np.random.default_rng(2026)
    stream = stream_state(rng)
    n = 50_000
    ours, raw = mixed(stream, n)
    expected = np.empty(4 * n)
    expected_raw = np.empty(n, dtype=np.uint64)
    for k in range(n):
        expected[4 * k] = rng.standard_normal()
        expected[4 * k + 1] = rng.random()
        expected[4 * k + 2] = rng.uniform(-0.3, 0.7)
        expected_raw[k] = rng.bit_generator.random_raw()
        expected[4 * k + 3] = rng.uniform(0.0, 2.0)
    assert np.array_equal(bits(ours), bits(expected))
    assert np.array_equal(raw, expected_raw)
    assert np.array_equal(stream, stream_state(rng))


def test_a_state_whose_halves_carry_is_stepped_with_the_carry():
    """The low half's sum wrapping past 2**64 carries into the high half (the one place 128-bit arithmetic
    is assembled by hand): a state and increment chosen so that the first step carries."""
    rng = np.random.default_rng(0)
    state = rng.bit_generator.state
    state["state"]["state"] = (1 << 128) - 1  # state * multiplier + inc: the low half wraps
    state["state"]["inc"] = (1 << 64) - 1 | 1  # odd, as PCG's increment always is
    rng.bit_generator.state = state
    stream = stream_state(rng)
    ours = np.array([next_uint64(stream) for _ in range(1000)], dtype=np.uint64)
    assert np.array_equal(ours, rng.bit_generator.random_raw(1000))


def test_a_half_used_32_bit_buffer_does_not_change_what_the_kernel_draws():
    """numpy's integers() below 2**32 leave half a 64-bit draw buffered; 64-bit draws skip it, and so does
    the kernel's copy of the state."""
    rng = np.random.default_rng(7)
    rng.integers(0, 5, size=3)
    assert rng.bit_generator.state["has_uint32"] == 1
    stream = stream_state(rng)
    assert np.array_equal(bits(normals(stream, 1000)), bits(rng.standard_normal(1000)))


def test_a_stream_is_a_copy_and_refuses_another_bit_generator():
    rng = np.random.default_rng(3)
    before = rng.bit_generator.state
    normals(stream_state(rng), 10)
    assert rng.bit_generator.state == before
    assert not stream_state(None).any()
    with pytest.raises(ValueError, match="PCG64, not MT19937"):
        stream_state(np.random.Generator(np.random.MT19937(0)))
