"""The `pcvcc` command: run tasks, check the model, generate, build, co-simulate, benchmark."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from pcvcc.config import DEFAULT_CONFIG, load_config
from pcvcc.errors import EXIT_OFF_PATH, EXIT_STOPPED, PcvccError
from pcvcc.locations import results_root

BACKENDS = ("python", "c", "fmu", "ssp")
EXIT_CODES = ("exit status: 0 done; 1 a check failed (check-model: its kinematics; generate --check); 2 bad input (config, "
              "arguments, a build, a path the pre-run refused); 3 a run ended with the robot stopped by a fault "
              "(tracking lost, oscillation, stale sensor, ...); 4 a run that did not follow its path to the config's "
              "accuracy (max |r_p - r| on the true state above run.max_err, default prerun.max_err = 1 mm), whatever "
              "the monitors did; for robustness and campaign, a row that did otherwise than it should (a fault, or "
              "an error over run.max_err, unless its plant's `expect` says so: docs/robustness.md)")


def _add_config(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", default=DEFAULT_CONFIG,
                   help="robot config TOML (default: %(default)s, the paper's simulation set; "
                        "pcvcc:experiment.toml is its experiment set)")


def _parser() -> argparse.ArgumentParser:
    """The command line: each subcommand's arguments are declared beside the function that runs it
    (`_declare_<command>`, which makes that function the subcommand's `command_function`)."""
    ap = argparse.ArgumentParser(prog="pcvcc", description=__doc__, epilog=EXIT_CODES)
    sub = ap.add_subparsers(dest="command", required=True)
    for declare in (_declare_run, _declare_check_model, _declare_generate, _declare_build,
                    _declare_results, _declare_robustness, _declare_campaign, _declare_identify,
                    _declare_fmu, _declare_export_ssp, _declare_mcu, _declare_bench):
        declare(sub)
    return ap


def _declare_run(sub: argparse._SubParsersAction) -> None:
    """`pcvcc run`'s arguments."""
    p = sub.add_parser("run", help="run a task closed-loop and print its Table 2 figures", epilog=EXIT_CODES)
    p.add_argument("task", nargs="?", help="task name (see --list)")
    p.add_argument("--list", action="store_true", help="list the tasks and exit")
    p.add_argument("--backend", default="python", choices=BACKENDS,
                   help="python: the step as CasADi Functions in Python; c: the generated C harness (pcvcc build); "
                        "fmu: the exported FMU co-simulated by fmpy (default: %(default)s)")
    p.add_argument("--scheme", default="pcvcc", choices=("pcvcc", "min-norm"),
                   help="pcvcc (default) or min-norm: the same step with kappa = 0")
    p.add_argument("--rate", type=float, default=None, help="control rate [Hz] (default: the config's)")
    p.add_argument("--plant", default="ideal", metavar="NAME",
                   help="the plant of the config's plant table to run against (default: ideal; see --list)")
    p.add_argument("--comm-step", type=float, default=None, metavar="SECONDS",
                   help="the fmu backend's communication step [s], any positive value (default: one period); "
                        "the FMU steps at its own sample instants inside each, or once per step (--output-hold)")
    p.add_argument("--output-hold", default=None, choices=("instant", "step"),
                   help="the FMU's output_hold: instant steps at every sample instant, step designs one command "
                        "per doStep for its whole length (default: step for a communication step of k > 1 whole "
                        "periods, which this master holds, else instant)")
    p.add_argument("--hold", type=int, default=None, metavar="K",
                   help="the python backend: step every K periods, each command designed for the K periods it "
                        "is held (default: 1)")
    p.add_argument("--fmi", type=int, default=2, choices=(2, 3), help="the fmu backend's FMI version (default: 2)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--out", type=Path, default=results_root(), help="results folder (default: %(default)s)")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument("--wide", action="store_true", help="print every figure of the run (the table is wider than "
                                                       "120 columns then)")
    p.add_argument("--log", choices=("npz", "mcap"), default="npz",
                   help="mcap: also write run.mcap (ROS 2 schemas, simulation time: docs/system.md) beside the log")
    p.add_argument("--csv", action="store_true",
                   help="write the per-period log as log.csv instead of the compact log.npz")
    p.add_argument("--no-prerun", action="store_true",
                   help="skip the kinematic pre-run that refuses a path the robot cannot follow")
    _add_config(p)
    p.set_defaults(command_function=_cmd_run)


def _cmd_run(args: argparse.Namespace) -> int:
    config = load_config(args.config)
    if args.list:
        for name, task in config.tasks.items():
            print(f"{name:22s} {task.description}")
        for name, plant in config.plants.items():
            print(f"plant {name:16s} {plant.description}")
        return 0
    if not args.task:
        raise PcvccError("run needs a task name", allowed=sorted(config.tasks))
    config.task(args.task)  # an unknown name fails here, listing the valid ones
    config.plant(args.plant)
    from pcvcc.runs.session import run_task

    result = run_task(config, args.task, backend=args.backend, scheme=args.scheme, rate_hz=args.rate,
                      out_dir=args.out, plots=not args.no_plots, comm_step=args.comm_step, hold=args.hold,
                      output_hold=args.output_hold,
                      fmi=args.fmi, plant=args.plant,
                      check=not args.no_prerun, csv=args.csv)
    if args.log == "mcap":
        _write_run_mcap(result)
    if "stopped" in result.summary:
        print(f"pcvcc: the FMU stopped the run: {result.summary['stopped']}", file=sys.stderr)
    if args.json:
        print(json.dumps(result.summary, sort_keys=True))
    else:
        print(result.table(wide=args.wide))
        print(f"log and figures: {result.folder}")
    return _exit_status(result.summary)


def _exit_status(summary: dict) -> int:
    """0; EXIT_STOPPED when the run ended with the robot stopped by a fault; else EXIT_OFF_PATH
    when it did not follow its path to the config's accuracy (each said in one line on stderr)."""
    from pcvcc.controller.faults import FAULT_BITS, STOPPING_FAULTS

    final = summary["final_fault"]
    status = 0
    if final & STOPPING_FAULTS:
        names = ", ".join(name for name, bit in FAULT_BITS.items() if final & bit)
        print(f"pcvcc: the run ended with the robot stopped (fault code {final}: {names}); "
              f"fault periods per bit: {summary['fault_periods']}", file=sys.stderr)
        status = EXIT_STOPPED
    if not summary.get("path_followed", True):
        print(f"pcvcc: the path was not followed: max |r_p - r| {summary['max_track_err']:.3g} m on the true state, "
              f"above run.max_err = {summary['max_err_allowed']:g} m", file=sys.stderr)
        status = status or EXIT_OFF_PATH
    return status


def _declare_check_model(sub: argparse._SubParsersAction) -> None:
    """`pcvcc check-model`'s arguments."""
    p = sub.add_parser(
        "check-model", help="compare the symbolic model with Pinocchio's numeric one",
        description="Print the arms (m, joints, limits), each task's start pose and the kinematic pre-run of "
                    "each task's path, then compare the symbolic kinematics with Pinocchio's numeric FK and "
                    "with finite differences.",
        epilog="exit status: 0 when the kinematics agree (FK and K within their tolerances), 1 when they do "
               "not; 2 bad input. Only the kinematics decide it: the arms, start poses and pre-runs are printed "
               "for reading, and a pre-run that refuses a path does not change the exit status (`pcvcc run` "
               "refuses that path itself, exit 2).")
    p.add_argument("--samples", type=int, default=50,
                   help="random joint configurations at which the two models are compared (default: %(default)s)")
    _add_config(p)
    p.set_defaults(command_function=_cmd_check_model)


def _cmd_check_model(args: argparse.Namespace) -> int:
    from pcvcc.runs.model_check import check_model

    config = load_config(args.config)
    report = check_model(config, samples=args.samples)
    print(report.text())
    return 0 if report.ok else 1


def _declare_generate(sub: argparse._SubParsersAction) -> None:
    """`pcvcc generate`'s arguments."""
    p = sub.add_parser("generate", help="generate a config's C: controller, plant, paths, their headers")
    p.add_argument("--out", type=Path, default=None,
                   help="folder of model folders (default: generated/ for the shipped default config, "
                        "build/generated/ for any other)")
    p.add_argument("--check", action="store_true",
                   help="regenerate into a temporary folder; exit 1 naming the files that differ")
    p.add_argument("--fixed-geometry", action="store_true",
                   help="the firmware build with the robot's parameters (limits, servo model, sensor figures) "
                        "folded into the step, model <name>_fixed in build/generated/ (default --out); its "
                        "parameter check refuses other values for them (docs/your-firmware.md)")
    _add_config(p)
    p.set_defaults(command_function=_cmd_generate)


def _cmd_generate(args: argparse.Namespace) -> int:
    from pcvcc.codegen.commands import generate_command

    return generate_command(args.config, args.out, args.check, fixed_geometry=args.fixed_geometry)


def _declare_results(sub: argparse._SubParsersAction) -> None:
    """`pcvcc results`'s arguments."""
    p = sub.add_parser("results", help="run every task and the baseline; print the markdown table of docs/results.md")
    p.add_argument("--backend", default="python", choices=BACKENDS,
                   help="the backend every task runs on, as for `run` (default: %(default)s)")
    p.add_argument("--out", type=Path, default=results_root(), help="results folder (default: %(default)s)")
    _add_config(p)
    p.set_defaults(command_function=_cmd_results)


def _cmd_results(args: argparse.Namespace) -> int:
    from pcvcc.runs.results import results_table

    table, refused = results_table(load_config(args.config), backend=args.backend, out_dir=args.out)
    print(table)
    if refused:   # the table is not whole: a refused task's exit status, as `pcvcc run` gives it
        print(f"pcvcc results: {len(refused)} task(s) could not start: {', '.join(refused)}", file=sys.stderr)
        return 2
    return 0


def _declare_build(sub: argparse._SubParsersAction) -> None:
    """`pcvcc build`'s arguments."""
    p = sub.add_parser("build", help="build a generated config's firmware harness and shared library "
                                     "into build/<name>/ (or, with --target, its Cortex-M programs)")
    p.add_argument("--target", default=None, choices=("cortex-m7", "cortex-m4f"),
                   help="cross-build for a Cortex-M target into build/mcu/<target>/ (cortex-m7: double, "
                        "fpv5-d16; cortex-m4f: float, fpv4-sp-d16)")
    p.add_argument("--fixed-geometry", action="store_true",
                   help="the fixed-geometry model (pcvcc generate --fixed-geometry): its harness and library "
                        "into build/<name>_fixed/, with --target its Cortex-M programs into build/mcu/<target>-fixed/")
    _add_config(p)
    p.set_defaults(command_function=_cmd_build)


def _cmd_build(args: argparse.Namespace) -> int:
    from pcvcc.codegen.commands import build_command, cross_build_command

    if args.target:
        return cross_build_command(args.config, args.target, fixed_geometry=args.fixed_geometry)
    return build_command(args.config, fixed_geometry=args.fixed_geometry)


def _declare_mcu(sub: argparse._SubParsersAction) -> None:
    """`pcvcc mcu`'s arguments."""
    p = sub.add_parser("mcu", help="build for the Cortex-M targets, run the step and the ok-straight loop in "
                                   "QEMU, compare with the host; print a table (or --json)")
    p.add_argument("--target", default=None, choices=("cortex-m7", "cortex-m4f"), help="one target (default: both)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout (progress on stderr)")
    p.add_argument("--root", type=Path, default=None, help="the builds' folder (default: build/mcu in the checkout)")
    p.add_argument("--fixed-geometry", action="store_true",
                   help="also build the fixed-geometry step (pcvcc generate --fixed-geometry) for each target, "
                        "count it on the same states and compare its outputs with the generic host twin's")
    _add_config(p)
    p.set_defaults(command_function=_cmd_mcu)


def _cmd_mcu(args: argparse.Namespace) -> int:
    from pcvcc.mcu.mcu_report import run_mcu, table

    report = run_mcu(load_config(args.config), [args.target] if args.target else None, args.root,
                     fixed_geometry=args.fixed_geometry)
    print(json.dumps(report, sort_keys=True) if args.json else table(report))
    return 0


def _declare_fmu(sub: argparse._SubParsersAction) -> None:
    """`pcvcc fmu`'s arguments."""
    p = sub.add_parser("fmu", help="export a config's controller as an FMI 2.0 or 3.0 Co-Simulation FMU")
    p.add_argument("--out", type=Path, default=None,
                   help="the .fmu to write (default: build/fmu/<name>.fmu, with --fmi 3 <name>-fmi3.fmu)")
    p.add_argument("--fmi", type=int, default=2, choices=(2, 3), help="FMI version (default: 2)")
    _add_config(p)
    p.set_defaults(command_function=_cmd_fmu)


def _write_run_mcap(result) -> None:
    """`run --log mcap`: run.mcap beside log.npz (pcvcc.runs.mcap_log)."""
    from pcvcc.runs.mcap_log import write_mcap

    write_mcap(result.log, result.folder / "run.mcap")


def _declare_export_ssp(sub: argparse._SubParsersAction) -> None:
    """`pcvcc export-ssp`'s arguments."""
    p = sub.add_parser("export-ssp", help="write the controller and plant FMUs joined as an SSP 1.0 system "
                                          "(<name>.ssp) for libcosim, fmpy and other SSP engines")
    p.add_argument("task", nargs="?", default="ok-straight", help="the task (default: %(default)s)")
    p.add_argument("--plant", default="ideal", help="the plant whose parameters the system binds (default: "
                                                    "%(default)s; every plant's are in resources/<plant>.ssv)")
    p.add_argument("--out", type=Path, default=None,
                   help="the .ssp to write (default: build/ssp/<config>-<task>-<plant>.ssp, where the ssp backend "
                        "writes it)")
    _add_config(p)
    p.set_defaults(command_function=_cmd_export_ssp)


def _cmd_export_ssp(args: argparse.Namespace) -> int:
    """`pcvcc export-ssp`: generate (if anything changed), export both FMUs, write the .ssp."""
    from pcvcc.backends.c import generate_for
    from pcvcc.backends.setup import setup_task
    from pcvcc.backends.ssp import default_ssp_path
    from pcvcc.codegen.ssp_export import export_ssp

    config = load_config(args.config)
    setup = setup_task(config, args.task, plant=args.plant)
    gen_dir, _ = generate_for(setup)
    out = args.out or default_ssp_path(setup)
    print(export_ssp(config, gen_dir, out.resolve(), task=args.task, plant=args.plant))
    return 0


def _cmd_fmu(args: argparse.Namespace) -> int:
    from pcvcc.codegen.commands import fmu_command

    return fmu_command(args.config, args.out, args.fmi)


def _declare_robustness(sub: argparse._SubParsersAction) -> None:
    """`pcvcc robustness`'s arguments."""
    p = sub.add_parser("robustness", help="run every plant of the config on ok-straight in parallel; print the "
                                          "table, write robustness.json and robustness.png", epilog=EXIT_CODES)
    p.add_argument("--backend", default="python", choices=("python", "c"),
                   help="python or the generated C harness, for every plant's run (default: %(default)s)")
    p.add_argument("--jobs", type=int, default=None, help="processes at a time (default: one per CPU)")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--out", type=Path, default=results_root() / "robustness",
                   help="folder of the runs, the JSON and the figure (default: %(default)s)")
    _add_config(p)
    p.set_defaults(command_function=_cmd_robustness)


def _cmd_robustness(args: argparse.Namespace) -> int:
    from pcvcc.runs.robustness import robustness_command

    if args.jobs is not None and args.jobs < 1:
        raise PcvccError(f"--jobs needs a whole number >= 1, got {args.jobs}", value=args.jobs)
    return robustness_command(args.config, args.backend, args.jobs, args.json, args.out)


def _numbers(text: str):
    """A command-line number or comma-separated list of them; what does not parse is kept as
    text, for the campaign's reader to name (with the option) in its one-line error."""
    def one(item: str):
        for kind in (int, float):
            try:
                return kind(item)
            except ValueError:
                pass
        return item
    items = [one(item.strip()) for item in text.split(",")]
    return items[0] if len(items) == 1 else items


def _declare_campaign(sub: argparse._SubParsersAction) -> None:
    """`pcvcc campaign`'s arguments."""
    p = sub.add_parser("campaign", help="run grids of sensor and servo specs x seeds (the config's [campaign] table, or "
                                         "these options) on dask.distributed with the C backend; print the table, "
                                         "write campaign.json and campaign.png", epilog=EXIT_CODES)
    p.add_argument("--task", default=None, help="the task (default: campaign.task, else ok-straight)")
    p.add_argument("--encoder-bits", type=_numbers, default=None, metavar="B,B,...",
                   help="encoder resolutions in bits, encoder_rad = 2 pi / 2^B (0: exact; default: campaign.encoder_bits)")
    p.add_argument("--pose-noise", type=_numbers, default=None, metavar="N,N,...",
                   help="localiser noise levels on x_sp, y_sp [m] and mu [rad] (default: campaign.pose_noise)")
    p.add_argument("--delay-periods", type=_numbers, default=None, metavar="D,D,...",
                   help="measurement delays [periods] (default: campaign.delay_periods)")
    p.add_argument("--lag-s", type=_numbers, default=None, metavar="TAU,TAU,...",
                   help="servo lags [s] (default: campaign.lag_s)")
    p.add_argument("--accel-limit", type=_numbers, default=None, metavar="A,A,...",
                   help="servo acceleration limits [rad/s^2] (0: none; default: campaign.accel_limit)")
    p.add_argument("--grid", type=lambda text: [g.strip() for g in text.split(",")], default=None,
                   metavar="NAME,...", help="run only these of the config's [campaign.grids.NAME] (default: the "
                                            "[campaign] table's own axes and every named grid; an axis option "
                                            "leaves the named grids out)")
    p.add_argument("--seeds", type=_numbers, default=None, metavar="N",
                   help="seeds 1 .. N, or a list S,S,... (default: campaign.seeds, else 1)")
    p.add_argument("--steps", type=_numbers, default=None, metavar="N",
                   help="run only each task's first N periods (default: campaign.steps, else the whole task)")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes of the LocalCluster (default: 2)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="an existing dask scheduler (tcp://host:8786) instead of a LocalCluster")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout (progress on stderr)")
    p.add_argument("--out", type=Path, default=results_root() / "campaign",
                   help="folder of campaign.json and campaign.png (default: %(default)s)")
    p.add_argument("--log", choices=("none", "mcap"), default="none",
                   help="mcap: also each run's log as OUT/runs/<plant>/run.mcap (ROS 2 schemas, simulation time: "
                        "docs/system.md), written by the worker that ran it")
    _add_config(p)
    p.set_defaults(command_function=_cmd_campaign)


def _cmd_campaign(args: argparse.Namespace) -> int:
    from pcvcc.runs.campaign import DEFAULT_WORKERS, campaign_command

    if args.workers is not None and (args.workers < 1 or args.scheduler):
        raise PcvccError(f"--workers needs a whole number >= 1 and no --scheduler (an existing cluster has its own), "
                         f"got {args.workers}", value=args.workers)
    overrides = {key: getattr(args, key) for key in ("task", "encoder_bits", "pose_noise", "delay_periods", "lag_s",
                                                     "accel_limit", "seeds", "steps", "grid")}
    return campaign_command(args.config, overrides, args.workers or DEFAULT_WORKERS, args.scheduler, args.json,
                            args.out, args.log)


def _declare_identify(sub: argparse._SubParsersAction) -> None:
    """`pcvcc identify`'s arguments."""
    p = sub.add_parser("identify", help="step-respond a MuJoCo plant's servos, fit time constant and droop, and "
                                        "write the time constants as what the law is told (the plant's "
                                        "controller.lag_s in the config file)")
    p.add_argument("--plant", default="mujoco", metavar="NAME", help="a MuJoCo plant (default: %(default)s)")
    p.add_argument("--task", default="ok-straight", help="whose start pose the servos are stepped at "
                                                         "(default: %(default)s)")
    p.add_argument("--check", action="store_true",
                   help="write nothing; exit 1 when the config's lag_s differs from what the servos measure")
    p.add_argument("--no-write", action="store_true", help="print and draw the fit only")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--out", type=Path, default=results_root() / "identify",
                   help="folder of the fit's JSON and figure (default: %(default)s)")
    _add_config(p)
    p.set_defaults(command_function=_cmd_identify)


def _cmd_identify(args: argparse.Namespace) -> int:
    from pcvcc.runs.identify import identify_command

    return identify_command(args.config, args.plant, args.task, args.check, not args.no_write, args.json, args.out)


def _declare_bench(sub: argparse._SubParsersAction) -> None:
    """`pcvcc bench`'s arguments."""
    p = sub.add_parser("bench", help="time the generated step against QP solvers, pink and the backends, "
                                     "on the same ok-straight states; print a table (or --json)")
    p.add_argument("--quick", action="store_true", help="a shorter run of the same measurements")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout (progress on stderr)")
    p.add_argument("--out", type=Path, default=None, help="also write the JSON to this file")
    p.add_argument("--build-dir", type=Path, default=None,
                   help="the bench's generated/ and build/ folder (default: build/bench in the checkout)")
    p.add_argument("--seed", type=int, default=6, help="seed of the --quick window of states")
    p.add_argument("--k-e", type=float, default=None,
                   help="[1/s] position-error gain in Eq. 12's right-hand side (default: 500)")
    p.add_argument("--no-kappa", action="store_true", help="Eq. 12 with kappa = 0 (min-norm)")
    _add_config(p)
    p.set_defaults(command_function=_cmd_bench)


def _cmd_bench(args: argparse.Namespace) -> int:
    from pcvcc.bench.run import BenchOptions, run_bench
    from pcvcc.codegen.build import default_build_dir
    from pcvcc.files import write_json

    options = BenchOptions(quick=args.quick, root=args.build_dir or default_build_dir("bench"), seed=args.seed,
                           kappa=not args.no_kappa, **({} if args.k_e is None else {"k_e": args.k_e}))
    report = run_bench(load_config(args.config), options)
    if args.out is not None:
        write_json(args.out, report.to_json())
    print(json.dumps(report.to_json(), sort_keys=True) if args.json else report.table())
    return 0


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        return args.command_function(args)
    except PcvccError as exc:
        print(f"pcvcc: error: {exc}", file=sys.stderr)
        return 2
