"""`pcvcc campaign`: grids of sensor and servo specifications x seeds on dask.distributed, as a
table, a JSON object and a figure (the true tracking error and the chatter against encoder
bits, localiser noise, servo lag and acceleration limit, faults marked).

Each grid point is one kinematic plant: encoders of 2 pi / 2^bits rad, a localiser with the
same noise on x_sp, y_sp [m] and mu [rad], a delay, a servo lag and an acceleration limit, one
noise seed; its law is told the same specs, the acceleration limit included (the plant's
`controller` settings, as the shipped plants in sim.toml: the estimator is designed from the
datasheet, the commands shaped within the limit, docs/actuators.md). The generated C holds its plants in a table
(`--plant NAME`), so the grid's plants are added to a copy of the config named
"<name>_campaign", generated and built once before any run; the workers only run the harness
(a worker that does not see the build, on another machine, builds it once there). Every figure
is on the true state (pcvcc.runs.metrics).
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import sys
from dataclasses import dataclass
from pathlib import Path

from pcvcc.backends.setup import check_parameters, setup_task
from pcvcc.codegen.build import BuildResult
from pcvcc.config.schema import IDEAL, Campaign, Config, ControllerSettings, Grid, GridExpect, PlantSpec, grid_axes
from pcvcc.config.starts import solved_task
from pcvcc.controller.faults import FAULT_BITS, STOPPING_FAULTS
from pcvcc.controller.params import task_parameters
from pcvcc.errors import EXIT_OFF_PATH, ConfigError, one_line
from pcvcc.files import write_json
from pcvcc.progress import ProgressBar
from pcvcc.runs.expect import failures
from pcvcc.runs.grid_expect import SPEC, judge

DEFAULT_WORKERS = 2
# each row's figures, as pcvcc.runs.metrics names them
FIGURES = ("max_track_err", "final_track_err", "chatter_rms", "max_abs_omega", "bound_share", "fault_bits",
           "fault_periods")
KEYS = ("plant", *SPEC, "seed", *FIGURES, "final_fault", "stopped", "steps", "max_err_allowed", "bound_from",
        "max_chatter_allowed", "failed")
# the law is told an acceleration limit once the controller settings hold one (`accel_limit`)
LAW_TOLD_ACCEL = "accel_limit" in {f.name for f in dataclasses.fields(ControllerSettings)}


@dataclass(frozen=True)
class Point:
    """One grid point: its sensors (None: the axis is not varied) and its seed."""

    encoder_bits: int | None
    pose_noise: float | None
    delay_periods: int | None
    lag_s: float | None
    seed: int
    accel_limit: float | None = None   # 0 is no limit: the point of an axis not varied

    @property
    def encoder_rad(self) -> float:
        """The encoders' resolution [rad]: 2 pi / 2^bits (0: exact)."""
        return 2 * math.pi / 2 ** self.encoder_bits if self.encoder_bits else 0.0

    @property
    def name(self) -> str:
        """The plant's name in the generated table: what varies, then the seed."""
        parts = [f"{tag}{value:g}" for tag, value in (("b", self.encoder_bits), ("n", self.pose_noise),
                                                      ("d", self.delay_periods), ("l", self.lag_s),
                                                      ("a", self.accel_limit))
                 if value is not None]
        return "-".join(["campaign", *parts, f"s{self.seed}"])

    def plant(self, config: Config) -> PlantSpec:
        """This point's kinematic plant, its law told the same specs over the config's [controller]
        (as load_config builds a [plants.NAME] table whose `controller` repeats its sensor keys)."""
        n = config.n_omega
        told: dict = {}
        truth: dict = dict(seed=self.seed)
        if self.encoder_bits is not None:
            truth["encoder_rad"] = told["encoder_rad"] = self.encoder_rad
        if self.pose_noise is not None:
            truth["pose_noise"] = told["pose_noise"] = (self.pose_noise,) * 3
        if self.delay_periods is not None:
            truth["delay_periods"] = told["delay_periods"] = self.delay_periods
        if self.lag_s is not None:
            told["lag_s"] = (self.lag_s,) * n
            truth["lag_s"] = told["lag_s"] if self.lag_s > 0 else ()   # () = servos that follow at once
        if self.accel_limit is not None:
            truth["accel_limit"] = (self.accel_limit,) * n
            if LAW_TOLD_ACCEL:
                told["accel_limit"] = truth["accel_limit"]
        spec = ", ".join(f"{k} = {v:g}" for k, v in (("encoder bits", self.encoder_bits),
                                                     ("localiser noise", self.pose_noise),
                                                     ("delay", self.delay_periods), ("lag [s]", self.lag_s),
                                                     ("accel limit [rad/s^2]", self.accel_limit))
                         if v is not None)
        return PlantSpec(name=self.name, description=f"campaign: {spec or 'ideal sensors'}, seed {self.seed}; "
                                                     "the law is told", **truth,
                         controller=dataclasses.replace(config.controller, **told))

    def to_json(self) -> dict:
        """The plant's truth at this point (an axis not varied is the ideal plant's)."""
        return dict(encoder_bits=self.encoder_bits or 0, encoder_rad=self.encoder_rad,
                    pose_noise=self.pose_noise or 0.0, delay_periods=self.delay_periods or 0,
                    lag_s=self.lag_s or 0.0, accel_limit=self.accel_limit or 0.0, seed=self.seed)


AXES = grid_axes()


def grid_points(axes: Grid, seeds: tuple[int, ...]) -> list[Point]:
    """Every point of one grid, seeds innermost (an acceleration limit of 0 is none: not varied)."""
    out = []
    for values in itertools.product(*[getattr(axes, k) or (None,) for k in AXES], seeds):
        kw = dict(zip(AXES, values[:-1]))
        kw["accel_limit"] = kw["accel_limit"] or None
        out.append(Point(**kw, seed=values[-1]))
    return out


def _grids(campaign: Campaign) -> list[Grid]:
    return ([campaign] if campaign.varied else []) + [g for _, g in campaign.grids]


def grid(campaign: Campaign) -> list[Point]:
    """Every point of the campaign: its own axes' grid (when it has one), then each named grid's
    points not already there, seeds innermost."""
    points: dict[str, Point] = {}
    for axes in _grids(campaign):
        for point in grid_points(axes, campaign.seeds):
            points.setdefault(point.name, point)
    return list(points.values())


def expectations(campaign: Campaign) -> dict[str, list[GridExpect | None]]:
    """Each point's plant name: the `expect` of every grid it is in (pcvcc.runs.grid_expect)."""
    out: dict[str, list[GridExpect | None]] = {}
    for axes in _grids(campaign):
        for point in grid_points(axes, campaign.seeds):
            out.setdefault(point.name, []).append(axes.expect)
    return out


def campaign_config(config: Config, points: list[Point], task: str) -> Config:
    """`config` with the grid's plants (and `ideal`) as its plant table, named "<name>_campaign":
    another model than the config's own (generated into build/generated/, never generated/).

    Raises:
        ConfigError: `task`'s start cannot be taken by the arms, or a point's parameters are
            ones the step refuses (naming the point).
    """
    plants = {IDEAL: config.plant(IDEAL)}
    run = solved_task(config, task)   # the campaign's task: its start is solved (or refused) before anything runs
    for point in points:
        plant = point.plant(config)
        check_parameters(config, task_parameters(config, run, settings=plant.controller),
                         f"campaign point {point.name}")
        plants[plant.name] = plant
    return dataclasses.replace(config, name=f"{config.name}_campaign", plants=plants)


def _run_point(config: Config, task: str, name: str, built: BuildResult, steps: int | None,
               mcap_dir: Path | None = None) -> dict:
    """One grid point in the C harness, on a worker: its figures on the true state, and, with
    `mcap_dir`, its log as mcap_dir/<plant>/run.mcap (written by the worker, on its machine)."""
    from pcvcc.backends.c import prepare, run_c
    from pcvcc.runs.metrics import run_metrics

    setup = setup_task(config, task, plant=name)
    if not built.harness.is_file():   # a worker on another machine: its own build, once (locked, by digest)
        _, built = prepare(setup)
    log = run_c(setup, built=built, steps=steps)
    if mcap_dir is not None:
        from pcvcc.runs.mcap_log import write_mcap

        write_mcap(log, mcap_dir / name / "run.mcap")
    figures = run_metrics(log, setup.task)
    final = int(log.col("fault")[-1])
    # judged once every run is in (a row's bound may be its twin's figure: pcvcc.runs.grid_expect)
    return dict(plant=name, **{k: figures[k] for k in FIGURES}, final_fault=final,
                stopped=bool(final & STOPPING_FAULTS), steps=setup.steps if steps is None else steps,
                max_err_allowed=None, bound_from=None, max_chatter_allowed=None, failed=None)


def _client(workers: int, scheduler: str | None):
    """A dask client: of a LocalCluster of `workers` processes, or of the scheduler at `scheduler`.

    Returns:
        The client and the cluster to close (None for an existing one).
    """
    import logging

    from dask.distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler, timeout="10s"), None
        except (OSError, TimeoutError, ValueError) as exc:
            raise ConfigError(f"--scheduler {scheduler}: cannot reach a dask scheduler there ({one_line(exc)})",
                              value=scheduler) from exc
    # one thread per worker: each run is one harness process, and the runs' order must not matter
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                           silence_logs=logging.ERROR)
    return Client(cluster), cluster


def run_campaign(config: Config, campaign: Campaign, *, workers: int = DEFAULT_WORKERS, scheduler: str | None = None,
                 generated_root: Path | None = None, build_root: Path | None = None, progress: bool = True,
                 say=None, mcap_dir: Path | None = None) -> list[dict]:
    """Run every point of `campaign` on dask.distributed with the C backend.

    Args:
        config: the robot (its plant table is not used: the grid is the campaign's).
        campaign: the grid, the task and the run length.
        workers: the LocalCluster's worker processes (without `scheduler`).
        scheduler: the address of an existing dask scheduler ("tcp://host:8786"); its workers
            must have pcvcc installed.
        generated_root, build_root: where the campaign's model is generated and built
            (pcvcc.backends.c.prepare's defaults: build/generated/ and build/).
        progress: a bar on stderr, one step per finished run.
        mcap_dir: where each run's log goes as <plant>/run.mcap (pcvcc.runs.mcap_log; None: no MCAP).

    Returns:
        One row per grid point (KEYS), in grid order, each judged by its grids' `expect`
        (pcvcc.runs.grid_expect).
    """
    from dask.distributed import as_completed

    from pcvcc.backends.c import prepare

    say = say or (lambda msg: print(f"pcvcc campaign: {msg}", file=sys.stderr, flush=True))
    points = grid(campaign)
    cfg = campaign_config(config, points, campaign.task)
    client, cluster = _client(workers, scheduler)   # an unreachable scheduler is refused before the build
    try:
        say(f"generating and building the C harness of {len(points)} plants ({cfg.name})")
        _, built = prepare(setup_task(cfg, campaign.task), generated_root=generated_root, build_root=build_root)
        say(f"{len(points)} runs of {campaign.task} on {len(client.scheduler_info()['workers'])} dask workers "
            f"({client.scheduler.address})")
        shared = client.scatter(cfg, broadcast=True)
        futures = {client.submit(_run_point, shared, campaign.task, p.name, built, campaign.steps, mcap_dir,
                                 pure=False): p for p in points}
        bar = ProgressBar("campaign", unit="runs") if progress else None
        rows: dict[str, dict] = {}
        if bar is not None:
            bar(0, len(points))
        for future in as_completed(futures):
            point = futures[future]
            rows[point.name] = {**future.result(), **point.to_json()}
            if bar is not None:
                bar(len(rows), len(points))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    out = [{k: rows[p.name][k] for k in KEYS} for p in points]
    judge(out, expectations(campaign), config.run_max_err)
    return out


def _faults(row: dict) -> str:
    return ", ".join(name for name, bit in FAULT_BITS.items() if row["fault_bits"] & bit)


def specs(rows: list[dict]) -> list[dict]:
    """The rows grouped by sensor and servo spec (over seeds): worst and mean error, worst chatter,
    the seeds whose run raised a fault and ended stopped, the error bound the spec was judged by
    (its seeds share it) and where it comes from, and the seeds that did otherwise than expected
    (why, from the first of them)."""
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        groups.setdefault(tuple(row[k] for k in SPEC), []).append(row)
    out = []
    for key, members in groups.items():
        errs = [r["max_track_err"] for r in members]
        failed = [r for r in members if r["failed"]]
        out.append(dict(zip(SPEC, key), seeds=len(members), max_track_err=max(errs),
                        mean_max_track_err=sum(errs) / len(errs),
                        chatter_rms=max(r["chatter_rms"] for r in members),
                        faulted=sum(1 for r in members if r["fault_bits"]),
                        stopped=sum(1 for r in members if r["stopped"]),
                        faults=", ".join(sorted({f for r in members for f in _faults(r).split(", ") if f})),
                        max_err_allowed=min(r["max_err_allowed"] for r in members),
                        bound_from=members[0]["bound_from"],
                        failed=len(failed), why=failed[0]["failed"] if failed else None))
    return out


def table(rows: list[dict]) -> str:
    """The campaign as a markdown table, one line per spec (its seeds' worst figures)."""
    head = ["encoder bits", "pose_noise [m, rad]", "delay [periods]", "lag [s]", "accel limit [rad/s^2]", "seeds",
            "max\\|r_p-r\\| worst [m]", "mean [m]", "chatter_rms worst [rad/s]", "faulted / stopped", "fault bits",
            "bound [m]", "as expected"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for s in specs(rows):
        outcome = f"**no** ({s['failed']} of {s['seeds']}: {s['why']})" if s["failed"] else "yes"
        lines.append(f"| {s['encoder_bits'] or 'exact'} | {s['pose_noise']:g} | {s['delay_periods']} | "
                     f"{s['lag_s']:g} | {s['accel_limit'] or 'none'} | {s['seeds']} | {s['max_track_err']:.2e} | "
                     f"{s['mean_max_track_err']:.2e} | {s['chatter_rms']:.4f} | {s['faulted']} / {s['stopped']} | "
                     f"{s['faults'] or '-'} | {s['max_err_allowed']:.2e} | {outcome} |")
    return "\n".join(lines)


# the figure's rows: each axis the grid varies, against which the others are lines
_AXIS_LABELS = {"encoder_bits": "encoder resolution [bits]", "pose_noise": "localiser noise [m and rad]",
                "lag_s": "servo lag [s]", "accel_limit": "servo acceleration limit [rad/s^2]",
                "delay_periods": "measurement delay [periods]"}


def _tick(axis: str, value: float) -> str:
    if value == 0:
        return {"encoder_bits": "exact", "accel_limit": "none"}.get(axis, "0")
    return f"{value:g}"


def write_figure(rows: list[dict], path: Path, title: str) -> Path:
    """The error and the chatter of every run against each axis the campaign varies (encoder
    bits, localiser noise, servo lag, acceleration limit, delay; one line per spec of the other
    axes); a run that raised a fault is a red cross, one that ended stopped a filled one."""
    from pcvcc.runs.plots import plt, save_png  # matplotlib only when a figure is drawn

    axes_shown = [a for a in _AXIS_LABELS if len({r[a] for r in rows}) > 1] or ["encoder_bits"]
    fig, axes = plt.subplots(len(axes_shown), 2, figsize=(13, 4.5 * len(axes_shown)), squeeze=False)
    colours = plt.get_cmap("tab20")
    for row_axes, axis in zip(axes, axes_shown):
        other = tuple(a for a in _AXIS_LABELS if a != axis)
        values = sorted({r[axis] for r in rows})
        at = {v: i for i, v in enumerate(values)}   # categorical: exact encoders and zero noise have a place
        series: dict[tuple, list[dict]] = {}
        for r in rows:
            series.setdefault(tuple(r[k] for k in other), []).append(r)
        # a spec of the other axes that this axis does not vary (another grid's) is not a line here
        series = {k: v for k, v in series.items() if len({r[axis] for r in v}) > 1} or series
        values = sorted({r[axis] for members in series.values() for r in members})
        at = {v: i for i, v in enumerate(values)}
        for col, (key, label) in enumerate((("max_track_err", "max |r_p - r| (true) [m]"),
                                            ("chatter_rms", "chatter_rms [rad/s]"))):
            ax = row_axes[col]
            for i, (spec, members) in enumerate(sorted(series.items())):
                colour = colours(i % 20)
                worst = {}
                for r in members:
                    worst[r[axis]] = max(worst.get(r[axis], 0.0), r[key])
                xs = sorted(worst)
                name = ", ".join(f"{k} {_tick(k, v)}" for k, v in zip(other, spec) if len({r[k] for r in rows}) > 1)
                ax.semilogy([at[x] for x in xs], [max(worst[x], 1e-16) for x in xs], "-", color=colour, lw=1.0,
                            label=name or "the other axes fixed")
                for r in members:
                    bad = bool(r["fault_bits"])
                    ax.plot(at[r[axis]], max(r[key], 1e-16), "X" if bad else "o", ms=9 if bad else 4,
                            color=("red" if r["stopped"] else "none") if bad else colour,
                            markeredgecolor="red" if bad else colour)
            ax.set_xticks(range(len(values)))
            ax.set_xticklabels([_tick(axis, v) for v in values])
            ax.set_xlabel(_AXIS_LABELS[axis])
            ax.set_ylabel(label)
            ax.grid(True, which="both", alpha=0.3)
            if col == 0:
                ax.legend(fontsize=6, ncol=2, title="worst over seeds; crosses: a fault (filled: stopped)",
                          title_fontsize=7)
    fig.suptitle(title)
    fig.tight_layout(rect=(0, 0, 1, 0.98))
    return save_png(fig, path, dpi=100)


def _expect_json(g: Grid) -> dict | None:
    return dataclasses.asdict(g.expect) if g.expect is not None else None


def campaign_command(config_source: str, overrides: dict, workers: int, scheduler: str | None, as_json: bool,
                     out: Path, log: str = "none") -> int:
    """The body of `pcvcc campaign`: run, print, write campaign.json and campaign.png (and, with
    log "mcap", each run's run.mcap under out/runs/<plant>/). Exit 0 when every run did what its
    grids expect (no fault, within its bound: run.max_err or N times its twin's error, and its
    chatter bound; pcvcc.runs.grid_expect); EXIT_OFF_PATH when one did not (the table's last
    column and one line on stderr say which and why)."""
    from pcvcc.config import load_config
    from pcvcc.config.load import load_campaign

    config = load_config(config_source)
    campaign = load_campaign(config, overrides)
    mcap_dir = out.resolve() / "runs" if log == "mcap" else None
    rows = run_campaign(config, campaign, workers=workers, scheduler=scheduler, mcap_dir=mcap_dir)
    figure = out / "campaign.png"
    obj = dict(config=config.name, task=campaign.task, backend="c", steps=rows[0]["steps"],
               grid={**{k: getattr(campaign, k) for k in (*AXES, "seeds")}, "expect": _expect_json(campaign)},
               grids={name: {**{k: getattr(g, k) for k in AXES}, "expect": _expect_json(g)} for name, g in campaign.grids},
               law_told_accel_limit=LAW_TOLD_ACCEL, points=rows, specs=specs(rows), figure=str(figure))
    write_json(out / "campaign.json", obj)
    write_figure(rows, figure, f"{config.name}: {campaign.task}, C backend, {len(rows)} runs; the law told each "
                               "plant's sensor and servo specs")
    faulted = [r for r in rows if r["fault_bits"]]
    if faulted:
        print(f"pcvcc campaign: {len(faulted)} of {len(rows)} runs raised a fault "
              f"({sum(r['stopped'] for r in faulted)} ended stopped): see the table's fault bits", file=sys.stderr)
    if as_json:
        import json

        print(json.dumps(obj, sort_keys=True))
    else:
        print(table(rows))
        print(f"figure: {figure}")
        if mcap_dir is not None:
            print(f"run logs: {mcap_dir}/<plant>/run.mcap")
    line = failures([(r["plant"], r["failed"]) for r in rows], "runs")
    if line:
        print(f"pcvcc campaign: {line}", file=sys.stderr)
        return EXIT_OFF_PATH
    return 0
