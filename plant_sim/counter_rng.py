"""A counter-based random number generator: a draw is a pure function of its coordinates.

``uniform(seed, stream, step, row, slot)`` hashes its five integer arguments (murmur3's 32-bit
finaliser applied in turn, with multiplications split so that every intermediate fits in a
signed 64-bit integer: the same code runs compiled and as plain Python). Because a draw depends
only on *where* it is used, never on how many draws came before, the in-process engine, a
batch row, and the ROS plant node get the same loss and noise whatever order they evaluate
things in, and a run is reproducible alone from its seed.
"""

from __future__ import annotations

import numpy as np

from plant_sim.jit import kernel

__all__ = ["STREAM_LINK", "STREAM_NOISE", "gaussian", "uniform"]

#: Streams keep the link's draws and the sensor noise's draws independent.
STREAM_LINK, STREAM_NOISE = 1, 2

_M32 = 0xFFFFFFFF


@kernel
def _mul32(a: int, c: int) -> int:
    """``(a * c) mod 2^32`` for ``0 <= a, c < 2^32`` without exceeding 2^49."""
    lo = a * (c & 0xFFFF)
    hi = ((a * (c >> 16)) & 0xFFFF) << 16
    return (lo + hi) & _M32


@kernel
def _fmix32(h: int) -> int:
    """murmur3's finaliser (a bijection of 32-bit integers with full avalanche)."""
    h ^= h >> 16
    h = _mul32(h, 0x85EBCA6B)
    h ^= h >> 13
    h = _mul32(h, 0xC2B2AE35)
    h ^= h >> 16
    return h


@kernel
def _hash(seed: int, stream: int, step: int, row: int, slot: int, salt: int) -> int:
    h = _fmix32((seed & _M32) ^ 0x9E3779B9)
    h = _fmix32(h ^ ((seed >> 32) & _M32))
    h = _fmix32(h ^ ((stream * 0x10001 + salt) & _M32))
    h = _fmix32(h ^ (step & _M32))
    h = _fmix32(h ^ ((step >> 32) & _M32))
    h = _fmix32(h ^ ((row * 64 + slot) & _M32))
    return h


@kernel
def uniform(seed: int, stream: int, step: int, row: int, slot: int) -> float:
    """A uniform draw in [0, 1) with 53 random bits, fixed by its coordinates."""
    a = _hash(seed, stream, step, row, slot, 0) >> 5  # 27 bits
    b = _hash(seed, stream, step, row, slot, 1) >> 6  # 26 bits
    return (a * 67108864.0 + b) / 9007199254740992.0


@kernel
def gaussian(seed: int, stream: int, step: int, row: int, slot: int) -> float:
    """A standard normal draw (Box-Muller on two :func:`uniform` draws of the slot)."""
    u1 = 1.0 - uniform(seed, stream, step, row, 2 * slot)  # in (0, 1]
    u2 = uniform(seed, stream, step, row, 2 * slot + 1)
    return np.sqrt(-2.0 * np.log(u1)) * np.cos(2.0 * np.pi * u2)
