"""The figures a reader of the paper expects (Figs. 6, 7, 9, 11, 13), as PNG."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from pcvcc.files import atomic_path  # noqa: E402
from pcvcc.model.urdf import inspect_arm  # noqa: E402
from pcvcc.runs.metrics import PAPER_PCVCC, paper_applies  # noqa: E402
from pcvcc.tasks.log import RunLog  # noqa: E402
from pcvcc.tasks.plant import Plant  # noqa: E402

_ROBOT_SNAPSHOTS = 4
_DEPTH_AXIS = 0.7   # an axis within 45 degrees of the line of sight is seen edge on
_TICKS = 4          # ticks per axis of a close-up 3D view (more print over each other)
_FLOOR = 1e-16      # the log axis's floor [m]: an error of 0 is drawn there
_SETTLE_SHARE = 0.01  # the first 1 % of a run is left out of the log axis's lower limit
_DPI = 90           # a 10 s run's figures in about 400 KB, its folder under 3 MB


def made_by(log: RunLog, setup) -> str:
    """What made a figure, for its title: task, scheme, plant, backend and rate."""
    backend = log.meta.get("backend", "?")
    return (f"{setup.task.name} ({setup.scheme}): {setup.plant.name} plant ({setup.plant.kind}), {backend} backend, "
            f"{1.0 / setup.h:g} Hz")


def save_png(fig, path: Path, dpi: int = _DPI) -> Path:
    """Write `fig` to `path` (its folder made, the file replaced whole) and close it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    plt.close(fig)
    return path


def _face_the_path(ax, pts: np.ndarray) -> None:
    """Equal axes and a camera on the normal of the path's best-fit plane, so a planar path is
    seen face on rather than edge on."""
    mid = (pts.max(axis=0) + pts.min(axis=0)) / 2
    half = (pts.max(axis=0) - pts.min(axis=0)).max() / 2 * 1.1 + 1e-9
    for setter, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), mid):
        setter(c - half, c + half)
    ax.set_box_aspect((1, 1, 1))
    _, sing, vt = np.linalg.svd(pts - pts.mean(axis=0), full_matrices=False)
    if sing[-1] > 1e-3 * sing[0]:
        return   # not planar: the default oblique view says more
    normal = vt[-1]
    if normal @ np.array([-1.0, 0.0, 1.0]) < 0:
        normal = -normal   # the same side for every path: from behind and above the robot
    ax.view_init(elev=np.degrees(np.arcsin(np.clip(normal[2], -1, 1))),
                 azim=np.degrees(np.arctan2(normal[1], normal[0])))
    # the axis the camera looks along is foreshortened to a sliver: its ticks would print over
    # each other and measure nothing of a path seen face on
    depth = int(np.argmax(np.abs(normal)))
    if abs(normal[depth]) > _DEPTH_AXIS:
        axis = (ax.xaxis, ax.yaxis, ax.zaxis)[depth]
        axis.set_ticklabels([])
        axis.set_label_text(axis.get_label_text() + " (depth)")


def _paths3d(log: RunLog, setup, folder: Path) -> None:
    """Fig. 6a/6b, 13a-b: the scene with the robot at a few instants, and each hand's path close up."""
    plant = Plant(setup.config)
    r, r_p = log.block("r"), log.block("r_p")
    q_all = log.data[:, 1:1 + 5 + 2 * log.m]
    fig = plt.figure(figsize=(15, 5.6))
    ax = fig.add_subplot(1, 3, 1, projection="3d")
    idx = np.linspace(0, len(log.data) - 1, _ROBOT_SNAPSHOTS).astype(int)
    for j, k in enumerate(idx):
        shade = min(1.0, 0.2 + 0.8 * j / max(1, len(idx) - 1))
        q = q_all[k]
        ax.plot(*plant.footprint(q).T, color=(0.2, 0.2, 0.2), alpha=shade, lw=1.2)
        for chain in plant.arm_points(q):
            ax.plot(*np.vstack([[chain[0][0], chain[0][1], 0.0], chain]).T, "o-", ms=2,
                    color=(0.6, 0.4, 0.1), alpha=shade, lw=1.2)
    ax.plot(*r[:, 0:3].T, color="tab:blue", lw=2.0, label="left hand")
    ax.plot(*r[:, 3:6].T, color="tab:red", lw=2.0, label="right hand")
    sl = np.c_[log.col("x_sl"), log.col("y_sl"), np.full(len(log.data), setup.config.platform.z_m)]
    ax.plot(*sl.T, color="tab:green", lw=1.5, label="mount point s_l")
    pts = np.vstack([r[:, :3], r[:, 3:], sl, plant.footprint(q_all[0]), plant.footprint(q_all[-1])])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = (hi - lo).max() * 1.05
    mid = (hi + lo) / 2
    ax.set_xlim(mid[0] - span / 2, mid[0] + span / 2)
    ax.set_ylim(mid[1] - span / 2, mid[1] + span / 2)
    ax.set_zlim(0, span)
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    ax.set_zlabel("Z [m]")
    ax.set_title("robot at t = " + ", ".join(f"{log.col('t')[k]:.1f}" for k in idx) + " s (darker = later)",
                 fontsize=10)
    ax.legend(loc="upper left", fontsize=8)
    for col, (side, color, sl_) in enumerate((("left", "tab:blue", slice(0, 3)), ("right", "tab:red", slice(3, 6)))):
        a = fig.add_subplot(1, 3, 2 + col, projection="3d")
        if setup.task.path.kind != "none":
            a.plot(*r_p[:, sl_].T, "k--", lw=1.0, label="desired r_p")
        a.plot(*r[:, sl_].T, color=color, lw=1.5, alpha=0.8, label=f"{side} hand r")
        a.plot(*r[:1, sl_].T, "ko", ms=4, label="start")
        a.set_xlabel("X [m]")
        a.set_ylabel("Y [m]")
        a.set_zlabel("Z [m]")
        for axis in (a.xaxis, a.yaxis, a.zaxis):
            axis.set_major_locator(MaxNLocator(_TICKS))
        _face_the_path(a, np.vstack([r_p[:, sl_], r[:, sl_]]) if setup.task.path.kind != "none" else r[:, sl_])
        a.set_title(f"{side} hand path", fontsize=10)
        a.legend(fontsize=8, loc="upper right")
        a.tick_params(labelsize=7)
    fig.suptitle(f"{made_by(log, setup)}: {setup.task.description}", fontsize=11)
    fig.tight_layout()
    save_png(fig, folder / "paths3d.png")


def _errors(log: RunLog, setup, folder: Path) -> None:
    """Fig. 6c-d and 11a: the error's components and its norm, on a log axis that starts at the
    run's own error level (the t = 0 sample sits on the path, 1e-16 m), with the lines the norm is
    judged by: the accuracy a run must keep (run.max_err: exit 4 above it), the tracking monitor's
    threshold, and the paper's figure where it was measured (the "OK" on the kinematic plant)."""
    t = log.col("t")
    cfg = setup.config
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(13.5, 4.4))
    if setup.task.path.kind == "none":
        for a in (a1, a2):
            a.text(0.5, 0.5, "(no path: a state-adjustment task)", ha="center", va="center", transform=a.transAxes)
            a.set_axis_off()
    else:
        err = log.block("r") - log.block("r_p")
        names = ["eps_lX", "eps_lY", "eps_lZ", "eps_rX", "eps_rY", "eps_rZ"]
        for i, name in enumerate(names):
            a1.plot(t, err[:, i], lw=1.0, label=name, ls="-" if i < 3 else "--")
        a1.set_xlabel("t [s]")
        a1.set_ylabel("r - r_p [m]")
        a1.set_title("end-effector error components (Fig. 6c-d)", fontsize=10)
        a1.legend(ncol=2, fontsize=8, loc="upper right")
        a1.ticklabel_format(axis="y", style="sci", scilimits=(-3, 3))
        track = log.col("track_err")
        a2.semilogy(t, np.maximum(track, _FLOOR), lw=1.0, color="k", label="||r_p - r||")
        lines = [(cfg.monitors.track_lost_m, "tab:red", f"tracking monitor {cfg.monitors.track_lost_m:g} m"),
                 (cfg.run_max_err, "tab:orange", f"run.max_err {cfg.run_max_err:g} m (exit 4 above)")]
        if paper_applies(setup.task, setup.plant):
            lines.append((PAPER_PCVCC["max_track_err"], "tab:blue",
                          f"paper, Table 2: {PAPER_PCVCC['max_track_err']:.3g} m"))
        for y, color, label in lines:
            a2.axhline(y, color=color, ls="--", lw=1.0, label=label)
        settled = track[t >= t[0] + _SETTLE_SHARE * (t[-1] - t[0])]
        low = np.percentile(settled[settled > 0], 1) if np.any(settled > 0) else _FLOOR
        top = 3 * max(track.max(), *(y for y, _, _ in lines))   # the highest line inside, not on the frame
        a2.set_ylim(10 ** np.floor(np.log10(max(low, _FLOOR))), top)
        a2.set_xlabel("t [s]")
        a2.set_ylabel("||r_p - r|| [m]")
        a2.set_title("tracking error norm (Fig. 11a)", fontsize=10)
        a2.grid(True, which="both", alpha=0.3)
        a2.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))   # beside: no line hides behind it
    fig.suptitle(made_by(log, setup), fontsize=11)
    fig.tight_layout()
    save_png(fig, folder / "errors.png")


def _platform(log: RunLog, setup, folder: Path) -> None:
    t = log.col("t")
    om = log.block("omega")
    tg = setup.task.target
    fig, ax = plt.subplots(2, 2, figsize=(12, 7))
    ax[0, 0].plot(t, om[:, 0], label="phi_l'")
    ax[0, 0].plot(t, om[:, 1], "--", label="phi_r'")
    ax[0, 0].set_ylabel("wheel velocity [rad/s]")
    ax[0, 0].set_title("drive wheels (Fig. 6e)")
    ax[0, 0].legend(loc="upper right")   # "best" searches every point: slow on an hour's log
    ax[0, 1].plot(t, log.col("mu"))
    ax[0, 1].set_ylabel("mu [rad]")
    ax[0, 1].set_title("heading (Fig. 11b)")
    ax[0, 1].ticklabel_format(axis="y", style="sci", scilimits=(-3, 3))
    ax[1, 0].plot(t, log.col("x_sl"), label="x_sl")
    ax[1, 0].plot(t, log.col("y_sl"), label="y_sl")
    ax[1, 0].axhline(tg.x_p, color="tab:blue", ls=":", lw=1, label="x_p")
    ax[1, 0].axhline(tg.y_p, color="tab:orange", ls=":", lw=1, label="y_p")
    ax[1, 0].set_ylabel("s_l [m]")
    ax[1, 0].set_title("left mount point (Figs. 6f, 11c)")
    ax[1, 0].legend(loc="upper right")
    for name, label in (("sp", "s_p (axle midpoint)"), ("sl", "s_l (left mount)")):
        x, y = log.col(f"x_{name}"), log.col(f"y_{name}")
        ax[1, 1].plot(1e3 * (x - x[0]), 1e3 * (y - y[0]), label=label)
    ax[1, 1].plot([0], [0], "ko", ms=4, label="start")
    ax[1, 1].set_xlabel("x - x(0) [mm]")
    ax[1, 1].set_ylabel("y - y(0) [mm]")
    ax[1, 1].set_title("platform displacement, top view")
    ax[1, 1].axis("equal")
    ax[1, 1].legend(fontsize=8, loc="upper right")
    for a in (ax[0, 0], ax[0, 1], ax[1, 0]):
        a.set_xlabel("t [s]")
    fig.suptitle(made_by(log, setup), fontsize=11)
    fig.tight_layout()
    save_png(fig, folder / "platform.png")


def _joints(log: RunLog, setup, folder: Path) -> None:
    """Fig. 6g-h: each arm's joint rates and angles, labelled with the URDF's joint names; one
    legend entry per kind of line (targets, limits, bounds), the legends beside the plots so that
    no bound line hides behind one."""
    t = log.col("t")
    m = log.m
    om = log.block("omega")
    cfg = setup.config
    tg = setup.task.target
    fig, ax = plt.subplots(2, 2, figsize=(14, 7.5), sharex=True)
    for side, (col, arm) in enumerate((("left", cfg.left), ("right", cfg.right))):
        names = inspect_arm(arm).joint_names
        vel = om[:, 2 + side * m:2 + (side + 1) * m]
        ang = log.block("theta_l" if side == 0 else "theta_r")
        target = tg.theta_lp if side == 0 else tg.theta_rp
        lower = cfg.theta_min[side * m:(side + 1) * m]
        upper = cfg.theta_max[side * m:(side + 1) * m]
        for j in range(m):
            line, = ax[0, side].plot(t, vel[:, j], lw=1.0, label=names[j])
            ax[1, side].plot(t, ang[:, j], lw=1.0, color=line.get_color(), label=names[j])
            ax[1, side].axhline(target[j], color=line.get_color(), ls=":", lw=0.8)
            for limit in (lower[j], upper[j]):   # a continuous joint has none
                if np.isfinite(limit):
                    ax[1, side].axhline(limit, color=line.get_color(), ls="--", lw=0.7, alpha=0.7)
        # every distinct bound (a URDF's velocity limits may differ per joint)
        joints = slice(2 + side * m, 2 + (side + 1) * m)
        for b in sorted(set(cfg.omega_min[joints] + cfg.omega_max[joints])):
            ax[0, side].axhline(b, color="k", ls="--", lw=0.8)
        kinds = [Line2D([], [], color="k", ls="--", lw=0.8, label="velocity bounds")]
        ax[0, side].set_title(f"{col} arm joint velocities (Fig. 6g)", fontsize=10)
        ax[0, side].set_ylabel("[rad/s]")
        ax[1, side].set_title(f"{col} arm joint angles (Fig. 6h)", fontsize=10)
        ax[1, side].set_ylabel("[rad]")
        ax[1, side].set_xlabel("t [s]")
        handles, _ = ax[0, side].get_legend_handles_labels()
        ax[0, side].legend(handles=handles + kinds, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        shown = [Line2D([], [], color="0.3", ls=":", lw=0.8, label="target"),
                 Line2D([], [], color="0.3", ls="--", lw=0.7, label="URDF limits")]
        handles, _ = ax[1, side].get_legend_handles_labels()
        ax[1, side].legend(handles=handles + shown, fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.suptitle(made_by(log, setup), fontsize=11)
    fig.tight_layout()
    save_png(fig, folder / "joints.png")


def cycle_ends(log: RunLog, period: float) -> np.ndarray:
    """The log's rows at the end of each whole cycle of a repeating path (t = k period, k >= 1)."""
    t = log.col("t")
    k = np.arange(1, int(np.floor(t[-1] / period + 1e-9)) + 1)
    rows = np.searchsorted(t, k * period - 1e-9)
    return rows[(rows < len(t)) & (np.abs(t[np.minimum(rows, len(t) - 1)] - k * period) < 1e-6)]


def _cycles(log: RunLog, setup, folder: Path) -> bool:
    """A repeating task: where each cycle ends, against where it should (its start's targets), on
    a log axis: the mount point, the heading and the joints, cycle after cycle."""
    period = setup.task.path.period
    rows = cycle_ends(log, period) if period > 0 else np.array([], dtype=int)
    if len(rows) < 2:
        return False
    t, tg, m = log.col("t")[rows], setup.task.target, log.m
    curves = {"|x_sl - x_p| [m]": np.abs(log.col("x_sl")[rows] - tg.x_p),
              "|y_sl - y_p| [m]": np.abs(log.col("y_sl")[rows] - tg.y_p),
              "|mu| [rad]": np.abs(log.col("mu")[rows]),
              "|theta_l - theta_lp| [rad]": np.linalg.norm(log.block("theta_l")[rows] - np.asarray(tg.theta_lp), axis=1),
              "|theta_r - theta_rp| [rad]": np.linalg.norm(log.block("theta_r")[rows] - np.asarray(tg.theta_rp), axis=1)}
    fig, ax = plt.subplots(figsize=(10, 5))
    for label, y in curves.items():
        ax.semilogy(t, np.maximum(y, _FLOOR), lw=1.2, label=label)
    ax.set_xlabel("t [s] (the end of each cycle)")
    ax.set_ylabel("off its start at the cycle's end")
    ax.set_title(f"every {period:g} s cycle's end, {len(rows)} cycles", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.suptitle(made_by(log, setup), fontsize=11)
    fig.tight_layout()
    save_png(fig, folder / "cycles.png")
    return True


def write_figures(log: RunLog, setup, folder: Path) -> list[Path]:
    """Write paths3d.png, errors.png, platform.png and joints.png into `folder`, and cycles.png
    for a task that repeats."""
    folder.mkdir(parents=True, exist_ok=True)
    for fn in (_paths3d, _errors, _platform, _joints):
        fn(log, setup, folder)
    names = ["paths3d.png", "errors.png", "platform.png", "joints.png"]
    if _cycles(log, setup, folder):
        names.append("cycles.png")
    return [folder / n for n in names]
