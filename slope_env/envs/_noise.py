"""Counter-based randomness of an episode: SplitMix64 of (episode key, counter).

Every ``reset`` makes exactly one call on the env's generator (the header of uniforms,
see :mod:`slope_env.envs._core`); the terrain's knot values and the per-step noise are
pure functions of (episode key, counter) -- SplitMix64 of a counter, Box-Muller for
normals -- so a vector env computes every copy's noise in a few array operations,
without a Python loop over per-copy generators, and still reproduces single envs.

Each function takes a Python ``int`` key (one episode; exact float64 arithmetic) or a
``uint64`` array of keys (many copies; the transcendental part of the normals in
float32, ~8x faster, within ~1e-6 of the scalar result).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["episode_key", "normal_pair", "uniform", "knot", "TERRAIN_COUNTER", "PREVIEW_COUNTER"]

_MASK = 0xFFFFFFFFFFFFFFFF
_GOLDEN, _M1, _M2 = 0x9E3779B97F4A7C15, 0xBF58476D1CE4E5B9, 0x94D049BB133111EB
_TWO_PI = 2.0 * math.pi
_2_32, _2_53 = 2.0 ** -32, 2.0 ** -53
#: Counters of the terrain knots (disjoint from the per-step counters).
TERRAIN_COUNTER = 1 << 63
#: Counters of the terrain map's preview noise (``PREVIEW_COUNTER + step * MAX_PREVIEWS +
#: j``; disjoint from the per-step and the terrain counters).
PREVIEW_COUNTER = 1 << 62


def episode_key(u_hi, u_lo):
    """The 64-bit noise key of an episode from two header uniforms (int, or uint64 array)."""
    if np.ndim(u_hi) == 0:
        return (int(float(u_hi) * 4294967296.0) << 32) | int(float(u_lo) * 4294967296.0)
    hi = (np.asarray(u_hi) * 4294967296.0).astype(np.uint64)
    lo = (np.asarray(u_lo) * 4294967296.0).astype(np.uint64)
    return (hi << np.uint64(32)) | lo


def _hash(key: int, counter: int) -> int:
    """SplitMix64: the ``counter``-th output of the generator seeded with ``key``."""
    z = (key + counter * _GOLDEN) & _MASK
    z = ((z ^ (z >> 30)) * _M1) & _MASK
    z = ((z ^ (z >> 27)) * _M2) & _MASK
    return z ^ (z >> 31)


def _hash_array(key: np.ndarray, counter) -> np.ndarray:
    z = key + np.asarray(counter).astype(np.uint64) * np.uint64(_GOLDEN)  # wraps mod 2^64
    z ^= z >> np.uint64(30)
    z *= np.uint64(_M1)
    z ^= z >> np.uint64(27)
    z *= np.uint64(_M2)
    z ^= z >> np.uint64(31)
    return z


def normal_pair(key, counter):
    """Two independent standard normals (Box-Muller on the two 32-bit halves)."""
    if type(key) is int:  # _hash, written out (the single env's hot path)
        z = (key + counter * _GOLDEN) & _MASK
        z = ((z ^ (z >> 30)) * _M1) & _MASK
        z = ((z ^ (z >> 27)) * _M2) & _MASK
        h = z ^ (z >> 31)
        r = math.sqrt(-2.0 * math.log(((h >> 32) + 0.5) * _2_32))
        a = _TWO_PI * ((h & 0xFFFFFFFF) * _2_32)
        return r * math.cos(a), r * math.sin(a)
    h = _hash_array(key, counter)
    u1 = (h >> np.uint64(32)).astype(np.float32)
    u1 += 0.5
    u1 *= _2_32
    r = np.log(u1)
    r *= -2.0
    np.sqrt(r, out=r)
    a = (h & np.uint64(0xFFFFFFFF)).astype(np.float32)
    a *= _TWO_PI * _2_32
    return r * np.cos(a), r * np.sin(a)


def uniform(key, counter):
    """A uniform in [0, 1) (53 bits)."""
    if type(key) is int:
        return (_hash(key, counter) >> 11) * _2_53
    return (_hash_array(key, counter) >> np.uint64(11)).astype(np.float64) * _2_53


def knot(key, k):
    """The terrain profile's value in [0, 1] at knot ``k`` (position k * spacing)."""
    if type(key) is int:
        return uniform(key, TERRAIN_COUNTER + int(k))
    return uniform(key, np.uint64(TERRAIN_COUNTER) + np.asarray(k).astype(np.uint64))
