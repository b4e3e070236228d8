"""The kernel's random draws: numpy's default bit generator (PCG64) and its ziggurat normal, compiled into
the kernel, drawing bit for bit what ``np.random.Generator(PCG64)`` draws (``tests/model/test_pcg64.py``).

Why not numba's own ``Generator`` methods: they call numpy's C bit generator through a function pointer
for every draw, an opaque call around which the loop saves and restores every live float. At 12 robots
those draws cost about 15 ns of a 120 ns robot-step (docs/performance.md). Here a stream is its state, a
(4,) uint64 array laid out as ``museum.model.kernel_data.stream_state`` makes it, advanced in place, and the
128-bit product of the PCG step is one multiply.

The algorithms are numpy's (``numpy/random/src/pcg64/pcg64.h``: the XSL-RR output of a 128-bit LCG,
stepped before each output; ``distributions.c``: ``next_double``, ``random_standard_normal``), with the
ziggurat tables of numpy (``museum.model.ziggurat``).
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from museum.model.jit_cache import compiled, entry_point, flush_if_changed
from museum.model.kernel_data import STREAM_INC_HI, STREAM_INC_LO, STREAM_STATE_HI, STREAM_STATE_LO
from museum.model.ziggurat import FI_DOUBLE as fi_double
from museum.model.ziggurat import KI_DOUBLE as ki_double
from museum.model.ziggurat import WI_DOUBLE as wi_double
from museum.model.ziggurat import ZIGGURAT_NOR_INV_R as ziggurat_nor_inv_r
from museum.model.ziggurat import ZIGGURAT_NOR_R as ziggurat_nor_r

MULTIPLIER_HI = np.uint64(2549297995355413924)
MULTIPLIER_LO = np.uint64(4865540595714422341)
"""PCG's default 128-bit multiplier, as its high and low 64 bits"""
ZERO = np.uint64(0)
ONE = np.uint64(1)
WORD = np.uint64(64)
ROTATION = np.uint64(58)
"""the output rotation is the state's top 6 bits"""
LOW_6 = np.uint64(63)
DOUBLE_SCALE = 1.0 / 9007199254740992.0
"""2**-53: a double in [0, 1) from the top 53 bits of a draw"""
LOW_8 = np.uint64(0xFF)
LOW_52 = np.uint64(0x000FFFFFFFFFFFFF)
EIGHT = np.uint64(8)
ELEVEN = np.uint64(11)


@intrinsic
def high_product(typingctx, a, b):
    """The high 64 bits of the 128-bit product of two uint64 (one ``mul`` on x86-64)."""
    sig = types.uint64(types.uint64, types.uint64)

    def codegen(context, builder, signature, args):
        wide = ir.IntType(128)
        product = builder.mul(builder.zext(args[0], wide), builder.zext(args[1], wide))
        return builder.trunc(builder.lshr(product, ir.Constant(wide, 64)), ir.IntType(64))

    return sig, codegen


@compiled
def next_uint64(stream: np.ndarray) -> np.uint64:
    """Step the 128-bit state (state * multiplier + increment, mod 2**128), then its XSL-RR output: the two
    halves xor-ed, rotated right by the top 6 bits."""
    hi, lo = stream[STREAM_STATE_HI], stream[STREAM_STATE_LO]
    product_lo = lo * MULTIPLIER_LO
    product_hi = high_product(lo, MULTIPLIER_LO) + lo * MULTIPLIER_HI + hi * MULTIPLIER_LO
    lo = product_lo + stream[STREAM_INC_LO]
    carry = ONE if lo < product_lo else ZERO
    hi = product_hi + stream[STREAM_INC_HI] + carry
    stream[STREAM_STATE_HI] = hi
    stream[STREAM_STATE_LO] = lo
    mixed = hi ^ lo
    rotation = hi >> ROTATION
    return (mixed >> rotation) | (mixed << ((WORD - rotation) & LOW_6))


@compiled
def next_double(stream: np.ndarray) -> float:
    """A double in [0, 1): ``Generator.random()``."""
    return np.float64(next_uint64(stream) >> ELEVEN) * DOUBLE_SCALE


@compiled
def uniform(stream: np.ndarray, low: float, high: float) -> float:
    """``Generator.uniform(low, high)``: low + (high - low) * a double in [0, 1)."""
    return low + (high - low) * next_double(stream)


@compiled
def ziggurat_draw(stream: np.ndarray) -> tuple[np.uint64, np.uint64, float]:
    """One try of the ziggurat: (the strip, the draw's 52 magnitude bits, the candidate value). The sign is
    applied as a product with +-1.0, which gives the bits of numpy's negation (zero included) without a
    branch the predictor cannot follow."""
    r = next_uint64(stream)
    idx = r & LOW_8
    r >>= EIGHT
    rabs = (r >> ONE) & LOW_52
    return idx, rabs, np.float64(rabs) * wi_double[idx] * (1.0 - 2.0 * np.float64(r & ONE))


@compiled
def standard_normal(stream: np.ndarray) -> float:
    """``Generator.standard_normal()``: numpy's ziggurat. Its fast path (about 99% of draws) is inlined where
    it is drawn; the rest is one compiled function (inlined at every draw, it cost 20 s of compile time)."""
    idx, rabs, x = ziggurat_draw(stream)
    if rabs < ki_double[idx]:
        return x
    return standard_normal_beyond(stream, idx, rabs, x)


@entry_point
def standard_normal_beyond(stream: np.ndarray, idx: np.uint64, rabs: np.uint64, x: float) -> float:
    """The ziggurat past a try that fell outside its strip's rectangle: the tail beyond ziggurat_nor_r from
    the base strip, else the wedge test under the density, and a new try while that rejects."""
    while True:
        if idx == 0:
            while True:
                xx = -ziggurat_nor_inv_r * np.log1p(-next_double(stream))
                yy = -np.log1p(-next_double(stream))
                if yy + yy > xx * xx:
                    if (rabs >> EIGHT) & ONE:
                        return -(ziggurat_nor_r + xx)
                    return ziggurat_nor_r + xx
        if (fi_double[idx - 1] - fi_double[idx]) * next_double(stream) + fi_double[idx] < np.exp(
            -0.5 * x * x
        ):
            return x
        idx, rabs, x = ziggurat_draw(stream)
        if rabs < ki_double[idx]:
            return x


flush_if_changed(globals())
