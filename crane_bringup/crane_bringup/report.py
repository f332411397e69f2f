"""The report of one or two recorded runs: metrics as JSON and plots as PNG (no rclpy).

Reads a bag (live lockstep, real time or offline: they hold the same topics), rebuilds the
run at the state steps and computes :mod:`crane_bringup.metrics`, per phase when the bag
carries its scenario (``crane.scenario`` in metadata.yaml). Two bags are drawn overlaid, e.g.
the anti-sway run and its baseline.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from crane_bringup.bag import BagError, custom_data, read_messages
from crane_bringup.metrics import SWAY_BAND_RAD, RunArrays, run_metrics, to_json
from crane_bringup.scenario import MoveAction, ScenarioError, parse


def run_from_bag(path: Path) -> tuple[RunArrays, dict[str, Any]]:
    """The run in a bag (states, sway and forces matched by stamp) and its scenario, if any."""
    states: dict[int, Any] = {}
    sway: dict[int, Any] = {}
    true_sway: dict[int, Any] = {}
    estimate: dict[int, Any] = {}
    force: dict[int, Any] = {}
    for m in read_messages(path):
        name = m.topic.rsplit("/", 1)[-1]
        if name == "trolley_state":
            states[m.log_time_ns] = m.msg
        elif name == "sway_angle":
            sway[m.log_time_ns] = m.msg
        elif name == "sway_angle_true":
            true_sway[m.log_time_ns] = m.msg
        elif name == "sway_angle_estimate":
            estimate[m.log_time_ns] = m.msg
        elif name == "drive_force":
            force[m.log_time_ns] = m.msg
    if not states:
        raise BagError(f"{path}: no trolley_state messages: not a crane run")
    keys = sorted(states)

    def col(source: dict[int, Any], field: str) -> np.ndarray:
        return np.array([getattr(source[k], field) if k in source else math.nan for k in keys])

    # The metrics judge the true sway where the bag has it (a simulated run), not the
    # sensor's reading (held, late, noisy or lost).
    truth = true_sway or sway
    run = RunArrays(
        t=np.array(keys) / 1e9,
        trolley_position=col(states, "trolley_position"),
        trolley_velocity=col(states, "trolley_velocity"),
        gantry_position=col(states, "gantry_position"),
        rope_length=col(states, "rope_length"),
        trolley_angle=np.nan_to_num(col(truth, "trolley_angle")),
        gantry_angle=np.nan_to_num(col(truth, "gantry_angle")),
        trolley_force=np.nan_to_num(col(force, "trolley")),
        gantry_force=np.nan_to_num(col(force, "gantry")),
        measured_trolley_angle=col(sway, "trolley_angle") if true_sway else None,
        estimated_trolley_angle=col(estimate, "trolley_angle") if estimate else None,
    )
    meta: dict[str, Any] = {"scenario": None}
    text = custom_data(path).get("crane.scenario")
    if text:
        import yaml

        try:
            meta["scenario"] = parse(yaml.safe_load(text), Path(path) / "metadata.yaml")
        except ScenarioError as exc:
            raise BagError(f"{path}: its scenario in metadata.yaml is invalid: {exc}") from None
    return run, meta


def bag_metrics(path: Path) -> dict[str, Any]:
    run, meta = run_from_bag(path)
    scenario = meta["scenario"]
    phases = scenario.phases() if scenario else []
    goals = (
        {e.t: vars(e.action) for e in scenario.timeline if isinstance(e.action, MoveAction)}
        if scenario
        else {}
    )
    out = run_metrics(run, phases, goals)
    out["bag"] = str(path)
    out["scenario"] = scenario.name if scenario else None
    return out


PANELS = (
    "position [m]",
    "trolley speed [m/s]",
    "sway angle [rad]",
    "drive force [kN]",
    "rope length [m]",
    "load x - its final value [m]",
)
MOVED_TOL = 1e-6  # an axis whose position, sway and force all stay within this is not drawn


def _moved(*arrays: np.ndarray) -> bool:
    return any(a.size and np.nanmax(a) - np.nanmin(a) > MOVED_TOL for a in arrays)


def _draw_run(ax, label: str, colour: str, r: RunArrays, gantry: bool) -> None:
    """One run's lines on the report's panels, all in ``colour``."""

    def line(a, y, style="-", what="", **kw):
        a.plot(r.t, y, style, color=colour, label=f"{label} {what}".strip(), **kw)
        a.lines[-1].set_gid(f"{label}:{what or 'value'}")

    line(ax[0], r.trolley_position, what="trolley")
    if gantry:
        line(ax[0], r.gantry_position, "--", what="gantry")
    line(ax[0], r.load_position, ":", what="load (x)")
    line(ax[1], r.trolley_velocity)
    if r.measured_trolley_angle is not None:
        line(ax[2], r.measured_trolley_angle, ".", what="sensor", ms=1.5, alpha=0.5)
    if r.estimated_trolley_angle is not None:
        line(ax[2], r.estimated_trolley_angle, "-.", what="estimate", lw=0.8)
    line(ax[2], r.trolley_angle, what="trolley")
    if gantry:
        line(ax[2], r.gantry_angle, "--", what="gantry")
    line(ax[3], r.trolley_force / 1e3, what="trolley")
    if gantry:
        line(ax[3], r.gantry_force / 1e3, "--", what="gantry")
    line(ax[4], r.rope_length)
    # the load's position relative to where it is at the end of the run
    line(ax[5], r.load_position - r.load_position[-1], what="load x")


def figure(runs: list[tuple[str, RunArrays]], phases: list[tuple[str, float, float]] | None = None):
    """The report's figure: one colour per run in every panel (line style = what is drawn:
    trolley solid, gantry dashed, load dotted), the gantry only if it moved in some run, the
    scenario's phases shaded and named, each legend right of its panel (off the data).

    Every line's ``gid`` is ``"<run label>:<what>"`` and every phase span's
    ``"phase:<name>"``, so a test reads the figure's artists, not its pixels.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.transforms import blended_transform_factory

    gantry = any(_moved(r.gantry_position, r.gantry_angle, r.gantry_force) for _, r in runs)
    fig, ax = plt.subplots(len(PANELS), 1, figsize=(12, 15), sharex=True)
    for i, (label, r) in enumerate(runs):
        _draw_run(ax, label, f"C{i}", r, gantry)
    ax[2].axhspan(-SWAY_BAND_RAD, SWAY_BAND_RAD, color="0.6", alpha=0.25, label="0.01 rad band")
    for k, (name, start, end) in enumerate(phases or []):
        for a in ax:
            span = a.axvspan(start, end, color="0.88" if k % 2 else "0.95", zorder=0, lw=0)
            span.set_gid(f"phase:{name}")
        top = blended_transform_factory(ax[0].transData, ax[0].transAxes)
        ax[0].text((start + end) / 2, 1.02, name, transform=top, ha="center", fontsize=8)
    for a, ylabel in zip(ax, PANELS, strict=True):
        a.set_ylabel(ylabel)
        a.grid(True, alpha=0.3)
        a.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, borderaxespad=0.0)
    ax[-1].set_xlabel("time [s]")
    fig.suptitle(" vs ".join(label for label, _ in runs))
    fig.tight_layout()
    return fig


def plot(
    runs: list[tuple[str, RunArrays]],
    out_png: Path,
    phases: list[tuple[str, float, float]] | None = None,
) -> Path:
    import matplotlib.pyplot as plt

    fig = figure(runs, phases)
    out_png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_png, dpi=90, bbox_inches="tight")  # the legends right of the panels
    plt.close(fig)
    return out_png


def report(bags: list[Path], out: Path) -> dict[str, Any]:
    """Metrics JSON and the plot for one bag or two overlaid; returns the metrics."""
    out.mkdir(parents=True, exist_ok=True)
    metrics = {}
    runs = []
    phases = None  # the first bag's scenario names the phases shaded in the plot
    for bag in bags:
        run, meta = run_from_bag(bag)
        label = Path(bag).name
        metrics[label] = bag_metrics(bag)
        runs.append((label, run))
        if phases is None and meta["scenario"] is not None:
            phases = meta["scenario"].phases()
    (out / "metrics.json").write_text(to_json(metrics))
    plot(runs, out / "report.png", phases)
    return metrics
