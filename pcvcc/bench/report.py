"""The bench's table and JSON: one row per measured thing, ratios to the generated C step."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

NOT_RUN = "not run"


@dataclass
class Row:
    """One line of the table.

    Attributes:
        name: what was timed.
        group: "step" (the generated controller), "qp" (a solver on Eq. 12), "ik" (pink),
            "task" (a whole closed-loop task).
        timed_by: "C clock" (CLOCK_MONOTONIC per call in a C program), "Python clock"
            (perf_counter_ns per call), "own timer" (the solver's report of its C/C++ time),
            "wall" (a whole run).
        median_ns: median per call [ns] (a whole task: its wall time).
        p99_ns: 99th percentile per call [ns].
        n: timed calls.
        checked: states whose answer was checked.
        wrong: answers off the reference by more than the tolerance, or reported failures.
        max_err: largest difference from the reference [rad/s].
        track_err: largest |r_p - r| of the closed loop this alternative drove [m].
        note: settings, what was modelled, why something is missing.
        instructions: instructions per call counted by callgrind, where it ran.
    """

    name: str
    group: str
    timed_by: str
    median_ns: float | None = None
    p99_ns: float | None = None
    n: int = 0
    checked: int = 0
    wrong: int | None = None
    max_err: float | None = None
    track_err: float | None = None
    note: str = ""
    instructions: float | None = None

    @property
    def correct(self) -> bool:
        return self.wrong == 0 and self.checked > 0

    def to_dict(self, step_ns: float | None) -> dict:
        out = asdict(self)
        out["ratio_to_c_step"] = _ratio(self.median_ns, step_ns)
        return out


def _ratio(a: float | None, b: float | None) -> float | None:
    if a is None or b is None or not b or math.isnan(a) or math.isnan(b):
        return None
    return a / b


def fastest_qp(rows: list[Row]) -> Row | None:
    """The fastest QP solve whose answers were all right, by median, whoever timed it."""
    candidates = [r for r in rows if r.group == "qp" and r.correct and r.median_ns is not None]
    return min(candidates, key=lambda r: r.median_ns, default=None)


@dataclass
class Report:
    """Everything one bench run measured."""

    rows: list[Row]
    step: dict
    machine: dict
    settings: dict
    notes: list[str] = field(default_factory=list)
    instructions: dict = field(default_factory=dict)

    @property
    def step_row(self) -> Row:
        return next(r for r in self.rows if r.group == "step" and r.timed_by == "C clock")

    def summary(self) -> dict:
        step_ns = self.step_row.median_ns
        best = fastest_qp(self.rows)
        return dict(
            # arithmetic operations, as `pcvcc generate` counts them; instructions add input
            # reads, output writes and constant loads
            step_ops=self.step["n_operations"],
            step_sx_instructions=self.step["n_instructions"],
            step_ns_median=step_ns,
            step_ns_p99=self.step_row.p99_ns,
            fastest_qp=None if best is None else f"{best.name} ({best.timed_by})",
            fastest_qp_ns_median=None if best is None else best.median_ns,
            speedup_vs_fastest_qp=None if best is None else _ratio(best.median_ns, step_ns),
        )

    def to_json(self) -> dict:
        step_ns = self.step_row.median_ns
        return dict(self.summary(), step=self.step, machine=self.machine, settings=self.settings,
                    rows=[r.to_dict(step_ns) for r in self.rows], notes=self.notes,
                    instructions_per_call=self.instructions)

    def table(self) -> str:
        step_ns = self.step_row.median_ns
        head = (f"{'what':34s} {'timed by':12s} {'median':>11s} {'p99':>11s} {'x C step':>9s} "
                f"{'wrong/checked':>14s} {'max err':>9s} {'track err':>9s}")
        lines = [head, "-" * len(head)]
        for r in self.rows:
            med = _time(r.median_ns, r.group == "task")
            p99 = _time(r.p99_ns, r.group == "task")
            ratio = _ratio(r.median_ns, step_ns)
            ratio_s = "" if ratio is None or r.group == "task" else f"{ratio:9.2f}"
            check = "" if r.wrong is None else f"{r.wrong}/{r.checked}"
            if r.median_ns is None:
                lines.append(f"{r.name:34s} {r.timed_by:12s} {r.note}")
                continue
            lines.append(f"{r.name:34s} {r.timed_by:12s} {med:>11s} {p99:>11s} {ratio_s:>9s} {check:>14s} "
                         f"{_num(r.max_err):>9s} {_num(r.track_err):>9s}")
        lines.append("")
        s = self.summary()
        if s["fastest_qp"] is None:
            lines.append("fastest correct QP solve: none measured")
        else:
            lines.append(f"generated step: {s['step_ops']} SX operations ({s['step_sx_instructions']} instructions), median {s['step_ns_median']:.0f} ns; "
                         f"fastest correct QP solve: {s['fastest_qp']}, median {s['fastest_qp_ns_median']:.0f} ns: "
                         f"the step is {s['speedup_vs_fastest_qp']:.2f} times faster")
        st = self.step
        cg = st.get("callgrind_instructions_per_call")
        size = st.get("object_size")
        lines.append(f"step in C: {'%.0f instructions per call (callgrind)' % cg if cg else 'no callgrind'}; "
                     f"work {st['work_bytes']} B per call (w {st['sz_w']} doubles, iw {st['sz_iw']} ints, "
                     f"arg/res pointers; LP64); "
                     + (f"{size['file']}: text {size['text']} B, data {size['data']} B (both steps)"
                        if size else "no `size`"))
        counted = {k: v for k, v in self.instructions.items() if v}
        if counted:
            lines.append("instructions per call (callgrind, repeatable): "
                         + "; ".join(f"{k} {v:.0f}" for k, v in counted.items()))
            pipeline = counted.get("C++ pipeline: kinematics + daqp on Eq. 12")
            step_count = counted.get("generated step (C)")
            if pipeline and step_count:
                lines.append(f"the generated step takes {pipeline / step_count:.1f} times fewer instructions than the "
                             f"C++ pipeline (Pinocchio kinematics + daqp), same run")
        lines.append(f"machine: {self.machine.get('cpu', '?')}, {self.machine.get('cpus', '?')} CPUs, "
                     f"load average {self.machine.get('load_before')} before, {self.machine.get('load_after')} after")
        lines.append("max err: largest |w - w_ref| over the checked states [rad/s]; track err: largest |r_p - r| "
                     "of the closed loop over the states' time span [m]; wrong: off by more than "
                     f"{self.settings.get('answer_tol')} rad/s, or the solver reported failure")
        lines.extend(f"note: {n}" for n in self.notes)
        lines.append("how each was run:")
        seen = set()
        for r in self.rows:
            if r.median_ns is not None and r.note and (r.name, r.note) not in seen:
                seen.add((r.name, r.note))
                lines.append(f"  {r.name} ({r.timed_by}): {r.note}")
        return "\n".join(lines)


def _time(ns: float | None, whole: bool) -> str:
    if ns is None or (isinstance(ns, float) and math.isnan(ns)):
        return "-"
    if whole:
        return f"{ns / 1e9:.3f} s"
    if ns >= 1e6:
        return f"{ns / 1e6:.2f} ms"
    if ns >= 1e4:
        return f"{ns / 1e3:.1f} us"
    return f"{ns:.0f} ns"


def _num(x: float | None) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.1e}"
