"""Per-vehicle random streams for the compiled kernels: SplitMix64 with ziggurat normals.

Why not ``np.random.Generator`` inside the kernels: a batch of N vehicles must reproduce N single
runs bit for bit (each vehicle its own seed), so every vehicle needs its own stream, and a batched
kernel cannot take N Generator objects. Each stream here is one ``uint64`` word in an (N,) or
(N, S) array that the kernel advances in place; the state is tiny, copyable (snapshot/replay) and
independent of the batch it sits in.

SplitMix64 (Steele, Lea and Flood, "Fast splittable pseudorandom number generators", OOPSLA 2014;
the seeding generator of xoshiro and of ``numpy``'s SeedSequence-free paths) passes BigCrush; its
period is 2^64 per stream. A stream starts at a 64-bit word hashed from (seed, stream name,
column) by SplitMix64's own finalizer (a bijection with full avalanche: one flipped input bit
flips each output bit with probability 1/2), two rounds on the seed, one on the name's 64-bit
BLAKE2 digest and one per column, so neighbouring seeds give unrelated streams and overlaps
within any simulation are astronomically unlikely. This is compiled and takes ~1 us, where
``np.random.SeedSequence`` took ~15 us per seed: an env reset seeds several streams.

Normals use the ziggurat method (Marsaglia and Tsang 2000, 128 layers): a draw takes one 64-bit
word, the layer from its low 7 bits and a signed 32-bit abscissa from its high 32 bits (disjoint
bits, so the layer and the value are independent), and is accepted at once with probability
0.97; otherwise the wedge test or the exponential tail sampler beyond R = 3.44 draws more words.
The distribution is exact up to the 2^-31 resolution of the abscissa. It costs ~3 ns a draw where
Box-Muller (log, square root and cosine, ~30 ns) was the largest single cost of the sensor models,
which draw ~24 normals per vehicle and step. A stream's draws depend only on its own history, so
batches still reproduce single runs bit for bit.

Example:
    >>> states = seed_streams([7, 8], "sensors")
    >>> draws = np.empty(2)
    >>> fill_normal(states, draws)  # one standard normal per vehicle, states advanced
"""

from __future__ import annotations

import functools
import hashlib
import math
import warnings
from collections.abc import Sequence

import numba
import numpy as np

from tvc_gym.physics.jit import jit

__all__ = ["fill_normal", "next_normal", "next_uniform", "seed_streams"]

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_ONE = np.uint64(1)
_S32 = np.uint64(32)
_LOW7 = np.uint64(127)
_TWO_POW_M53 = 2.0**-53


def _ziggurat_tables() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Marsaglia and Tsang's 128-layer normal ziggurat for 32-bit signed abscissae.

    Returns ``(k, w, f)``: layer i accepts ``|j| < k[i]`` at once, scales ``x = j w[i]``, and
    ``f[i] = exp(-x_i^2 / 2)`` at its right edge (Marsaglia and Tsang 2000, "The ziggurat method
    for generating random variables", J. Stat. Software 5(8), function ``zigset``).
    """
    m1 = 2.0**31
    dn = tn = 3.442619855899
    vn = 9.91256303526217e-3
    k = np.zeros(128, dtype=np.int64)
    w = np.zeros(128)
    f = np.zeros(128)
    q = vn / math.exp(-0.5 * dn * dn)
    k[0] = int(dn / q * m1)
    k[1] = 0
    w[0] = q / m1
    w[127] = dn / m1
    f[0] = 1.0
    f[127] = math.exp(-0.5 * dn * dn)
    for i in range(126, 0, -1):
        dn = math.sqrt(-2.0 * math.log(vn / dn + math.exp(-0.5 * dn * dn)))
        k[i + 1] = int(dn / tn * m1)
        tn = dn
        f[i] = math.exp(-0.5 * dn * dn)
        w[i] = dn / m1
    return k, w, f


_ZIG_K, _ZIG_W, _ZIG_F = _ziggurat_tables()
_ZIG_R = 3.442619855899  # start of the tail

if numba.config.DISABLE_JIT:  # plain Python: numpy scalars warn on the intended uint64 wraparound
    warnings.filterwarnings(
        "ignore", "overflow encountered", RuntimeWarning, r"tvc_gym\.physics\.rng"
    )


def seed_streams(
    seeds: int | Sequence[int] | np.ndarray, stream: str, count: int = 1
) -> np.ndarray:
    """Initial stream states for each vehicle seed.

    Args:
        seeds: one non-negative integer seed (< 2^64) per vehicle (or one int for a single
            vehicle); an integer array is taken as is.
        stream: a name that separates independent uses of the same seed ("wind", "sensors", ...).
        count: streams per vehicle (e.g. one per sensor), as columns.

    Returns:
        (N,) uint64 if ``count == 1`` else (N, count) uint64. Vehicle i's row depends only on
        ``seeds[i]``, ``stream`` and its column, never on the other vehicles.
    """
    if int(count) != count or count < 1:
        raise ValueError(f"count must be an integer >= 1, got {count}")
    if isinstance(seeds, np.ndarray) and seeds.dtype.kind in "iu":
        values = seeds.reshape(-1)
        if values.dtype.kind == "i" and values.size and values.min() < 0:
            raise ValueError(f"seeds must be non-negative integers, got {values.min()}")
        words = values.astype(np.uint64)
    else:
        seeds = [seeds] if isinstance(seeds, int | np.integer) else list(seeds)
        for seed in seeds:
            if isinstance(seed, bool | str) or int(seed) != seed or not 0 <= seed < 2**64:
                raise ValueError(f"seeds must be integers in [0, 2**64), got {seed!r}")
        words = np.array([int(seed) for seed in seeds], dtype=np.uint64)
    states = np.empty((words.size, int(count)), dtype=np.uint64)
    _derive_states(words, np.uint64(_stream_key(stream)), states)
    return states[:, 0].copy() if count == 1 else states


@functools.cache
def _stream_key(stream: str) -> int:
    """64-bit digest of a stream name."""
    return int.from_bytes(hashlib.blake2b(stream.encode(), digest_size=8).digest(), "little")


@jit
def _mix64(z):
    """SplitMix64's output function (Stafford's variant 13): a bijection on 64-bit words."""
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    return z ^ (z >> _S31)


@jit
def _derive_states(words, key, out):
    """Stream states ``out[j, c]`` of seed words ``words[j]`` under the name digest ``key``."""
    for j in range(out.shape[0]):
        base = _mix64(_mix64(_mix64(words[j] + _GOLDEN) + _GOLDEN) ^ key)
        for c in range(out.shape[1]):
            out[j, c] = _mix64(base + np.uint64(c + 1) * _GOLDEN)


@jit
def next_word(states, index):
    """Advance ``states[index]`` (a uint64 array element) and return its next 64-bit word.

    SplitMix64: the state steps by the golden-ratio increment and the output is its finalizer;
    ``next_uniform`` and the ziggurat normals are built on it.
    """
    z = states[index] + _GOLDEN
    states[index] = z
    return _mix64(z)


@jit
def next_uniform(states, index):
    """Advance ``states[index]`` (a uint64 array element) and return a uniform draw in (0, 1]."""
    return ((next_word(states, index) >> _S11) + _ONE) * _TWO_POW_M53


@jit
def _layer_draw(states, index):
    """One word: the layer (low 7 bits) and a signed 32-bit abscissa (high 32 bits)."""
    word = next_word(states, index)
    j = np.int64(word >> _S32)
    if j >= 2147483648:
        j -= 4294967296
    return np.int64(word & _LOW7), j


@jit
def _ziggurat_rest(states, index, layer, j):
    """The ziggurat's slow path: the wedges, the tail (Marsaglia's ``nfix``), and retries.

    Inlined like the rest: as an outlined call it made every draw ~5x slower (the stream array's
    reference count is then maintained around every draw, not only on this 3 % path).
    """
    while True:
        x = j * _ZIG_W[layer]
        if layer == 0:  # the tail beyond R, by Marsaglia's exponential rejection
            while True:
                t = -math.log(next_uniform(states, index)) / _ZIG_R
                y = -math.log(next_uniform(states, index))
                if y + y >= t * t:
                    break
            return _ZIG_R + t if j > 0 else -_ZIG_R - t
        f0, f1 = _ZIG_F[layer - 1], _ZIG_F[layer]
        if f1 + next_uniform(states, index) * (f0 - f1) < math.exp(-0.5 * x * x):
            return x
        layer, j = _layer_draw(states, index)
        if abs(j) < _ZIG_K[layer]:
            return j * _ZIG_W[layer]


@jit
def next_normal(states, index):
    """Advance ``states[index]`` and return a standard normal draw (the ziggurat, module doc)."""
    layer, j = _layer_draw(states, index)
    if abs(j) < _ZIG_K[layer]:  # 97 % of draws: one word and a multiply
        return j * _ZIG_W[layer]
    return _ziggurat_rest(states, index, layer, j)


@jit
def fill_normal(states, out):
    """Fill ``out[i]`` with one standard normal from ``states[i]``, for every vehicle i."""
    for i in range(out.shape[0]):
        out[i] = next_normal(states, i)
