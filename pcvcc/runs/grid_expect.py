"""What each row of `pcvcc campaign` must do, and whether it did (docs/robustness.md, "What a
grid's row must do").

Every row must raise no fault bit. Its error bound is its grids' (a point in two grids runs once
and must meet both; the tighter bound is the one reported):

- a grid without `expect`, or whose `expect` has no `twin`: run.max_err;
- a grid with `expect = { twin = AXIS, within = N }`: a row whose AXIS is not 0 must be within N
  times the max error of its twin, the row of the same specs with AXIS at 0, worst over the twin's
  seeds (the hardware's own figure: a 12-bit encoder cannot do 1 mm, but a lag must not make it
  worse than N times what it does without); the twins themselves are held to run.max_err;
- `expect.max_chatter`: every row's chatter_rms within it.

A row's figures are only known once every run is in, so the rows are judged after the runs.
"""

from __future__ import annotations

import math

from pcvcc.config.schema import GridExpect
from pcvcc.controller.faults import FAULT_BITS

# the specification that names a row over its seeds (pcvcc.runs.campaign's rows)
SPEC = ("encoder_bits", "encoder_rad", "pose_noise", "delay_periods", "lag_s", "accel_limit")
RUN_MAX_ERR = "run.max_err"


def _spec(row: dict, **replaced) -> tuple:
    return tuple(replaced.get(k, row[k]) for k in SPEC)


def _twin(row: dict, axis: str) -> tuple:
    """The spec of `row`'s twin: the same specs with `axis` at 0 (exact encoders: no resolution)."""
    return _spec(row, **{axis: 0, **({"encoder_rad": 0.0} if axis == "encoder_bits" else {})})


def _worst(rows: list[dict]) -> dict[tuple, float]:
    """Each spec's worst max error over its seeds (NaN counts as over any bound)."""
    out: dict[tuple, float] = {}
    for row in rows:
        err = row["max_track_err"]
        out[_spec(row)] = max(out.get(_spec(row), 0.0), math.inf if math.isnan(err) else err)
    return out


def bound(row: dict, expects: list[GridExpect | None], worst: dict[tuple, float], max_err: float
          ) -> tuple[float, str, float | None]:
    """(error bound [m], where it comes from, chatter bound or None) of `row` under its grids'
    expectations (module docstring)."""
    best, source, chatter = math.inf, RUN_MAX_ERR, None
    for expect in expects or [None]:
        value, why = max_err, RUN_MAX_ERR
        if expect is not None and expect.twin is not None and row[expect.twin] != 0:
            ref = worst[_twin(row, expect.twin)]
            value, why = expect.within * ref, f"{expect.within:g} x its {expect.twin} = 0 twin's {ref:.3g} m"
        if value < best:
            best, source = value, why
        if expect is not None and expect.max_chatter is not None:
            chatter = expect.max_chatter if chatter is None else min(chatter, expect.max_chatter)
    return best, source, chatter


def judge(rows: list[dict], expects: dict[str, list[GridExpect | None]], max_err: float) -> None:
    """Fill in each row's `max_err_allowed`, `bound_from`, `max_chatter_allowed` and `failed`
    (None, or why not in words without "|": they go in a markdown table's cell).

    Args:
        rows: the campaign's rows (pcvcc.runs.campaign.KEYS), every run's figures in.
        expects: each row's plant name: the expectations of the grids it is in.
        max_err: run.max_err [m].
    """
    worst = _worst(rows)
    for row in rows:
        allowed, source, chatter = bound(row, expects.get(row["plant"], []), worst, max_err)
        problems = []
        if row["fault_bits"]:
            names = ", ".join(name for name, bit in FAULT_BITS.items() if row["fault_bits"] & bit)
            problems.append(f"raised fault {names}")
        if not row["max_track_err"] <= allowed:   # NaN is over any bound
            where = (f"run.max_err {allowed:g} m" if source == RUN_MAX_ERR
                     else f"{source} ({allowed:.3g} m)")
            problems.append(f"max error {row['max_track_err']:.3g} m over {where}")
        if chatter is not None and not row["chatter_rms"] <= chatter:
            problems.append(f"chatter_rms {row['chatter_rms']:.4f} rad/s over {chatter:g}")
        row.update(max_err_allowed=allowed, bound_from=source, max_chatter_allowed=chatter,
                   failed="; ".join(problems) or None)
