"""What a row of `pcvcc robustness` or `pcvcc campaign` must do, and whether it did.

A row's expectation is its plant's `expect` words (PlantSpec.expect; a campaign grid's point has
none): with none, the run must follow its path within run.max_err on the true state and raise no
fault bit. Each word adds what the row is there to show:

- "fault": the run raises some fault bit (which one is not said);
- a fault bit by name ("oscillation", "stale", ...: pcvcc.controller.faults.FAULT_BITS): that bit
  is raised; bits not named may come with it (a robot stopped by one loses its tracking too);
- "off-path": the run ends over run.max_err (a failure no monitor can see, shown on purpose).

A row that expects a fault has no error bound: a stopped robot leaves its path. A row that
expects none fails on any fault bit.
"""

from __future__ import annotations

from pcvcc.controller.faults import FAULT_BITS
from pcvcc.errors import ConfigError

ANY_FAULT = "fault"
OFF_PATH = "off-path"


def words() -> tuple[str, ...]:
    """Every word an `expect` may hold."""
    return (ANY_FAULT, OFF_PATH, *FAULT_BITS)


def check_expect(where: str, expect: tuple[str, ...]) -> None:
    """Refuse an `expect` holding a word that is neither a fault bit nor one of ours.

    Raises:
        ConfigError: naming `where` (plants.NAME.expect) and the word.
    """
    unknown = [w for w in expect if w not in words()]
    if unknown:
        raise ConfigError(f"{where}: unknown expectation {', '.join(map(repr, unknown))}", allowed=words())


def _names(bits: int) -> str:
    return ", ".join(name for name, bit in FAULT_BITS.items() if bits & bit)


def verdict(expect: tuple[str, ...], fault_bits: int, max_track_err: float, max_err: float) -> str | None:
    """None when the row did what `expect` says (module docstring); else why not, in words (no
    "|": the words go in a markdown table's cell).

    Args:
        fault_bits: every fault bit the run raised (OR over its periods).
        max_track_err: its max |r_p - r| on the true state [m].
        max_err: the run's bound, run.max_err [m].
    """
    named = [w for w in expect if w in FAULT_BITS]
    wants_fault = ANY_FAULT in expect or bool(named)
    problems = []
    if ANY_FAULT in expect and not fault_bits:
        problems.append("expected a fault, raised none")
    missing = [w for w in named if not fault_bits & FAULT_BITS[w]]
    if missing:
        problems.append(f"expected fault {', '.join(missing)}, not raised")
    if fault_bits and not wants_fault:
        problems.append(f"raised fault {_names(fault_bits)}")
    if OFF_PATH in expect:
        if max_track_err <= max_err:
            problems.append(f"expected off its path, max error {max_track_err:.3g} m within {max_err:g} m")
    elif not wants_fault and not max_track_err <= max_err:   # NaN is over any bound
        problems.append(f"max error {max_track_err:.3g} m over run.max_err {max_err:g} m")
    return "; ".join(problems) or None


def failures(rows: list, what: str) -> str | None:
    """One line naming the rows that did otherwise than expected and why, or None."""
    bad = [(name, why) for name, why in rows if why]
    if not bad:
        return None
    return (f"{len(bad)} of {len(rows)} {what} did otherwise than expected: "
            + "; ".join(f"{name} ({why})" for name, why in bad))
