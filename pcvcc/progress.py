"""Progress on long runs, on stderr (stdout stays clean for --json)."""

from __future__ import annotations

import sys
import time


class ProgressBar:
    """A one-line bar on a terminal; a few plain lines otherwise (CI logs)."""

    def __init__(self, label: str, stream=None, unit: str = "steps"):
        self.label = label
        self.unit = unit  # what k counts, for the plain lines
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.start: float | None = None   # the first call's time: a build before the run is not its time
        self._last_quarter = -1

    def __call__(self, k: int, total: int) -> None:
        if self.start is None:
            self.start = time.monotonic()
        frac = k / total if total else 1.0
        elapsed = time.monotonic() - self.start
        if self.tty:
            bar = "#" * int(30 * frac)
            self.stream.write(f"\r{self.label} [{bar:<30}] {100 * frac:5.1f}% {elapsed:6.1f} s")
            if k >= total:
                self.stream.write("\n")
            self.stream.flush()
        else:
            quarter = int(4 * frac)
            if quarter != self._last_quarter:
                self._last_quarter = quarter
                self.stream.write(f"{self.label}: {100 * frac:3.0f}% ({k}/{total} {self.unit}, {elapsed:.1f} s)\n")
                self.stream.flush()
