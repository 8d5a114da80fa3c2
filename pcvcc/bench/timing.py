"""Timing statistics: nearest-rank percentiles, as the C programs compute them."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Stats:
    """Statistics of per-call times [ns].

    Attributes:
        n: number of samples.
        median: nearest-rank 50th percentile [ns].
        p99: nearest-rank 99th percentile [ns].
        min: fastest sample [ns].
        max: slowest sample [ns].
    """

    n: int
    median: float
    p99: float
    min: float
    max: float

    def to_dict(self) -> dict:
        return dict(n=self.n, median=self.median, p99=self.p99, min=self.min, max=self.max)


def nearest_rank(sorted_ns: np.ndarray, pct: float) -> float:
    """The smallest sample with at least pct percent of the samples at or below it."""
    n = len(sorted_ns)
    return float(sorted_ns[max(1, math.ceil(pct * n / 100.0)) - 1])


def stats(ns) -> Stats:
    """Statistics of a sequence of times [ns]; empty gives NaNs."""
    arr = np.sort(np.asarray(ns, dtype=float).ravel())
    if arr.size == 0:
        nan = float("nan")
        return Stats(0, nan, nan, nan, nan)
    return Stats(n=int(arr.size), median=nearest_rank(arr, 50.0), p99=nearest_rank(arr, 99.0),
                 min=float(arr[0]), max=float(arr[-1]))
