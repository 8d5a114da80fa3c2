"""The noise of a simulated sensor: one specified generator that the Python world and the C
world (firmware_sim/pcvcc_world.c) both implement, so that a seed gives the same run in both.

xoshiro256** (Blackman and Vigna) seeded by four splitmix64 outputs of the seed; a normal deviate
by Box-Muller from two uniforms u1, u2 = (next >> 11) 2^-53: z = sqrt(-2 ln(1 - u1)) cos(2 pi u2).
Python's math.sqrt, log and cos are the C library's, which the C world calls too.
"""

from __future__ import annotations

import math

_MASK = (1 << 64) - 1
TWO_PI = 6.283185307179586
_UNIT = 2.0 ** -53


def _rotl(x: int, k: int) -> int:
    return ((x << k) | (x >> (64 - k))) & _MASK


class Normal:
    """A stream of standard normal deviates.

    Args:
        seed: any whole number >= 0 (the plant's `seed`).
    """

    def __init__(self, seed: int):
        state, words = seed & _MASK, []
        for _ in range(4):   # splitmix64
            state = (state + 0x9E3779B97F4A7C15) & _MASK
            z = state
            z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
            z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
            words.append(z ^ (z >> 31))
        self._s = words

    def _next(self) -> int:
        s = self._s
        result = (_rotl((s[1] * 5) & _MASK, 7) * 9) & _MASK
        t = (s[1] << 17) & _MASK
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = _rotl(s[3], 45)
        return result

    def __call__(self) -> float:
        u1 = (self._next() >> 11) * _UNIT
        u2 = (self._next() >> 11) * _UNIT
        return math.sqrt(-2.0 * math.log(1.0 - u1)) * math.cos(TWO_PI * u2)
