"""The randomness of a simulated plant: one specified generator that the Python world and the C
world (firmware_sim/world/pcvcc_world.c) both implement, so that a seed gives the same run in both.

xoshiro256** (Blackman and Vigna), its four words the splitmix64 outputs of the seed: stream 0
(the sensors' noise) takes outputs 1-4, stream 1 (the readings' ages and dropouts) 5-8, stream 2
(the periods' jitter) 9-12, so that a plant's events do not shift its noise. From one output x:
- a uniform in [0, 1): u = (x >> 11) 2^-53;
- a whole number in a..b: a + ((x >> 32) (b - a + 1)) >> 32 (integer arithmetic, exact in both);
- a normal deviate, by Box-Muller from two uniforms u1, u2: z = sqrt(-2 ln(1 - u1)) cos(2 pi u2).
Python's math.sqrt, log and cos are the C library's, which the C world calls too.
"""

from __future__ import annotations

import math

_MASK = (1 << 64) - 1
TWO_PI = 6.283185307179586
_UNIT = 2.0 ** -53
NOISE, EVENTS, JITTER = 0, 1, 2   # the streams of a plant's seed


def _rotl(x: int, k: int) -> int:
    return ((x << k) | (x >> (64 - k))) & _MASK


class Random:
    """One stream of a seed.

    Args:
        seed: any whole number >= 0 (the plant's `seed`).
        stream: which four splitmix64 outputs seed it (NOISE, EVENTS, JITTER).
    """

    def __init__(self, seed: int, stream: int = NOISE):
        state, words = (seed + 4 * stream * 0x9E3779B97F4A7C15) & _MASK, []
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

    def uniform(self) -> float:
        """A uniform deviate in [0, 1)."""
        return (self._next() >> 11) * _UNIT

    def integer(self, a: int, b: int) -> int:
        """A whole number uniform in a..b (a <= b)."""
        return a + (((self._next() >> 32) * (b - a + 1)) >> 32)

    def normal(self) -> float:
        """A standard normal deviate."""
        u1 = self.uniform()
        u2 = self.uniform()
        return math.sqrt(-2.0 * math.log(1.0 - u1)) * math.cos(TWO_PI * u2)


class Normal(Random):
    """A stream of standard normal deviates (stream NOISE of `seed`)."""

    def __init__(self, seed: int):
        super().__init__(seed, NOISE)

    def __call__(self) -> float:
        return self.normal()
