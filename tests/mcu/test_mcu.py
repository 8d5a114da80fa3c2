"""The generated step on the emulated Cortex-M7 (double) and Cortex-M4F (float): clean builds,
outputs bit for bit against the host twin, the float build within its rounding of the double
one, the same fault codes, its cost, and the whole ok-straight loop in the emulator."""

from __future__ import annotations

import dataclasses
import json
import shutil
import subprocess

import numpy as np
import pytest

from pcvcc.cli import main
from pcvcc.codegen import cross, flags
from pcvcc.controller.memory import memory_layout
from pcvcc.controller.params import ParamLayout
from pcvcc.controller.faults import FAULT_INPUT, FAULT_OVERFLOW, FAULT_SINGULAR, FAULT_STALE
from pcvcc.errors import BuildError
from pcvcc.mcu import qemu, records

TARGETS = ("cortex-m7", "cortex-m4f")


@pytest.mark.parametrize("target", TARGETS)
def test_the_generated_objects_have_no_state_and_need_only_libm(mcu_results, target):
    b = mcu_results[target].build
    obj = b.build_dir / "obj" / f"{b.name}_controller.o"
    sections = dict(cross._sections(obj))
    assert not any(n for s, n in sections.items() if s.startswith((".data", ".bss"))), sections
    needed = cross._undefined(obj)
    assert needed and needed <= cross.LIBM[b.target.precision]
    if b.target.precision == "float":
        assert not any(s.startswith("__aeabi_d") for s in needed)  # no double in software
    # -std=c99: no fused multiply-add anywhere in the step (it would change the last bits)
    dis = subprocess.run([shutil.which("arm-none-eabi-objdump"), "-d", str(obj)], capture_output=True, text=True,
                         check=True).stdout
    assert "vadd" in dis and not any(op in dis for op in ("vfma", "vfms", "vfnma", "vfnms"))
    # the link map check ran on a real map: the programs pull in libm's sin (or sinf) members
    members = cross._archive_members(b.build_dir / "steps.map")
    assert any(a == "libm.a" and s in ("sin", "sinf") for a, _, _, s in members)
    assert b.checks


@pytest.mark.parametrize("target", TARGETS)
def test_the_target_equals_the_host_bit_for_bit_with_the_same_libm_results(mcu_results, mcu_states, target):
    f = mcu_results[target].figures
    assert f["outputs_compared"] == mcu_states.n * (f["outputs_compared"] // mcu_states.n) > 9000
    assert f["outputs_identical"] == f["outputs_compared"] and f["max_abs_diff"] == 0.0
    assert not f["libm_misses"] and f["trace_equals_counted"] and f["step_status_nonzero"] == 0
    assert f["faults_on_states"] == 0


def test_the_double_target_is_casadi_up_to_libm_and_the_float_one_within_its_rounding(mcu_results):
    d = mcu_results["cortex-m7"].figures["max_abs_diff_vs_casadi_double"]
    # newlib's sin/cos differ from glibc's by 1 ulp on some calls; the feedback gain
    # 1/(h sigma_min(K)) ~ 5e3 s^-1 carries a 1e-16 m difference into omega at ~1e-12 rad/s
    assert d["r"] <= 1e-15 and d["omega"] <= 1e-11
    f = mcu_results["cortex-m4f"].figures["max_abs_diff_vs_casadi_double"]
    # float: r is rounded to ~|r| 2^-24 ~ 1e-7 m through the kinematics, and omega sees that error
    # through the same feedback gain: 1e-7 m x 5e3 1/s = 5e-4 rad/s; a 10x margin on neither
    assert f["r"] <= 1e-6 and f["omega"] <= 1e-3
    assert f["r"] > 1e-9  # it is a float build


def test_instructions_per_call_are_repeatable(mcu_results, mcu_states):
    m4f = mcu_results["cortex-m4f"]
    f = m4f.figures
    assert 1000 < f["instructions_min"] <= f["instructions_median"] <= f["instructions_max"] < 20000
    assert f["stack_bytes"] >= f["stack_bytes_static"] > 0  # the painted stack includes libm's frames
    # deterministic: another run counts the same instructions on every state, to the +-1 of the
    # tick's phase against the instructions (another file name, another phase)
    work = m4f.build.build_dir / "run"
    qemu.run_program(m4f.build.target, m4f.build.programs["steps"], [str(work / "states.bin"),
                                                                      str(work / "again.bin"), "-"])
    again = records.read_outputs(work / "again.bin", mcu_states.setup.step, "float")
    first = records.read_outputs(work / "out.bin", mcu_states.setup.step, "float")
    assert np.abs(qemu.instructions(again.ticks, again.overhead_ticks)
                  - qemu.instructions(first.ticks, first.overhead_ticks)).max() <= 1
    m7 = mcu_results["cortex-m7"].figures
    assert 1000 < m7["instructions_median"] < 20000


@pytest.mark.parametrize("target", TARGETS)
def test_the_step_takes_under_a_quarter_of_a_1khz_period(mcu_results, config, target):
    # the firmware's budget: the slowest call at the target's quoted clock and its pessimistic
    # CPI within a quarter of the period, leaving the rest for sensing, the bus and the servos
    b, f = mcu_results[target].build, mcu_results[target].figures
    worst_s = f["instructions_max"] * b.target.cpi[1] / b.target.clock_hz
    assert worst_s <= config.period / 4, f"{target}: {worst_s * 1e6:.1f} us per call"


@pytest.mark.xfail(strict=True, reason="the instruction budgets are not met (M7 8755, M4F 8327 instructions; the M4F's "
                   "stack, 844 B, is): see docs/performance.md and `pcvcc mcu`")
def test_the_step_meets_issue_19s_instruction_and_stack_budgets(mcu_results):
    m7, m4f = mcu_results["cortex-m7"].figures, mcu_results["cortex-m4f"].figures
    assert m7["instructions_median"] <= 6000
    assert m4f["instructions_median"] <= 6000 and m4f["stack_bytes"] <= 1024


def test_the_icount_clock_counts_instructions():
    # 3.2 SysTick ticks per instruction: 25 MHz core clock, 2^7 ns per instruction
    assert qemu.TICKS_PER_INSTRUCTION == pytest.approx(3.2)
    assert list(qemu.instructions(np.array([3 + 3200, 3 + 6400]), 3)) == [1000, 2000]


def test_the_float_controller_tracks_ok_straight_closed_loop_in_the_emulator(mcu_results, config):
    f = mcu_results["cortex-m4f"].figures
    assert f["closed_loop_periods"] == config.periods("ok-straight") + 1
    assert f["closed_loop_fault_periods"] == 0
    assert f["closed_loop_max_track_err"] <= 2e-6
    m7 = mcu_results["cortex-m7"].figures
    assert m7["closed_loop_fault_periods"] == 0 and m7["closed_loop_max_track_err"] <= 2e-6


def test_the_float_build_reports_the_same_faults_as_the_double_build(mcu_results, mcu_states, config):
    layout = ParamLayout.for_arms(config.m)
    base = {k: v[100:101].copy() for k, v in mcu_states.inputs.items()}
    cases, expect = [], []

    def case(code, **changes):
        inputs = {k: v.copy() for k, v in base.items()}
        for name, (index, value) in changes.items():
            inputs[name][0, index] = value
        cases.append(inputs)
        expect.append(code)

    case(0)
    case(FAULT_INPUT, q=(3, np.nan))
    case(FAULT_INPUT, r_p=(0, np.inf))            # as a float, DBL_MAX would let this pass as overflow
    case(FAULT_INPUT, dr_p=(2, -np.inf))
    # s is the step's own state (the runtime carries s_next back), not a reading: it is not
    # checked each period, and an infinite s stops the robot as overflowed arithmetic
    case(FAULT_OVERFLOW, s=(1, np.inf))
    case(FAULT_SINGULAR, p=(layout.field("kkt_floor").offset, 1e3))  # every eigenvalue below the floor
    stale = config.stale_periods
    memory = memory_layout(config.m, config.max_delay_periods)
    case(FAULT_STALE, seq=(0, 7.0), mem=(memory.field("last_seq").offset, 7.0))  # seq unchanged ...
    cases[-1]["mem"][0, memory.field("stale").offset] = stale - 1                # ... for the stale_periods-th period
    # (a refused parameter is the runtime's fault, raised when they are set: tests/fmu and the example
    # firmware check it; the step programme checks them once, with the first state's)
    theta_max = layout.field("theta_max").offset
    # a joint past its limit, the estimate with it (else the jump is an innovation): stopped at it, no fault
    past = float(base["p"][0, theta_max]) + 0.4
    case(0, q=(5, past), mem=(memory.field("q_est").offset + 5, past))
    inputs = {k: np.vstack([c[k] for c in cases]) for k in base}
    states = dataclasses.replace(mcu_states, periods=np.arange(len(cases)), inputs=inputs)
    faults, omega = {}, {}
    for target in TARGETS:
        b = mcu_results[target].build
        work = b.build_dir / "faults"
        path = records.write_states(states, work / "states.bin", b.target.precision)
        qemu.run_program(b.target, b.programs["steps"], [str(path), str(work / "out.bin"), "-"])
        out = records.read_outputs(work / "out.bin", states.setup.step, b.target.precision)
        faults[target] = out.values["fault"].ravel().astype(int)
        omega[target] = out.values["omega"]
    assert list(faults["cortex-m7"]) == expect
    assert list(faults["cortex-m4f"]) == expect
    # the joint past its limit may only move back, at full speed, in both
    omega_min = float(base["p"][0, layout.field("omega_min").offset + 2])
    assert omega["cortex-m7"][-1, 2] == omega["cortex-m4f"][-1, 2] == np.float32(omega_min) < 0


def test_pcvcc_mcu_json_has_the_report_keys(mcu_results, mcu_root, capsys):
    assert main(["mcu", "--target", "cortex-m4f", "--json", "--root", str(mcu_root)]) == 0
    report = json.loads(capsys.readouterr().out)
    t = report["targets"]["cortex-m4f"]
    for key in ("precision", "instructions_median", "text_bytes", "stack_bytes", "work_bytes", "outputs_compared",
                "outputs_identical", "max_abs_diff", "closed_loop_max_track_err"):
        assert key in t, key
    assert t["precision"] == "float"
    assert t["instructions_median"] == mcu_results["cortex-m4f"].figures["instructions_median"]


def test_the_fixed_geometry_step_on_the_emulated_m4f_equals_the_generic_host_twin(mcu_results, mcu_states, config,
                                                                                  mcu_root):
    # folded at float precision (codegen/fold.py): the float build's outputs are the generic's, bit for bit
    from pcvcc.mcu.mcu_report import run_fixed

    fixed = run_fixed(config, mcu_results["cortex-m4f"], mcu_states, mcu_root, lambda msg: None)
    assert fixed["model"] == "sim_f32_fixed" and fixed["step_status_nonzero"] == 0
    generic = mcu_results["cortex-m4f"].figures
    assert fixed["outputs_identical"] == fixed["outputs_compared"] == generic["outputs_compared"]
    assert fixed["step_ops"] < fixed["generic_step_ops"]


def test_a_missing_toolchain_is_one_line_naming_the_packages(monkeypatch):
    monkeypatch.setattr(cross.shutil, "which", lambda name: None)
    reason = cross.missing_toolchain()
    assert "\n" not in reason and all(p in reason for p in cross.TOOLCHAIN_PACKAGES)


def test_an_unknown_target_is_refused(config, tmp_path):
    with pytest.raises(cross.BuildError, match="unknown target 'cortex-m0'.*cortex-m7"):
        cross.cross_build(config, "cortex-m0", tmp_path)


def test_the_firmware_example_runs_on_the_emulated_m4f(mcu_results):
    # built by the cross build with every warning an error, from the controller, the runtime and
    # the board's startup; run_program raises unless it exits 0 (parameters taken, every period
    # healthy, the hands held within 1 um)
    b = mcu_results["cortex-m4f"].build
    assert b.target.precision == "float"
    qemu.run_program(b.target, b.programs["example"], [], timeout=120)


def test_each_target_compiles_the_generated_c_with_its_own_line_of_flags_mk():
    for target in TARGETS:
        opt = flags.target_optimisation(target)
        assert opt[0].startswith("-O") and "-ffast-math" not in opt and not any("contract" in f for f in opt)
    with pytest.raises(BuildError, match="PCVCC_OPT_CORTEX_M0"):
        flags.target_optimisation("cortex-m0")
