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


def plot(runs: list[tuple[str, RunArrays]], out_png: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(6, 1, figsize=(10, 15), sharex=True)
    for label, r in runs:
        ax[0].plot(r.t, r.trolley_position, label=f"{label} trolley")
        ax[0].plot(r.t, r.gantry_position, "--", label=f"{label} gantry")
        ax[0].plot(r.t, r.load_position, ":", label=f"{label} load (x)")
        # the load's position relative to where it is at the end of the run
        ax[5].plot(r.t, r.load_position - r.load_position[-1], label=f"{label} load x")
        if r.measured_trolley_angle is not None:
            ax[2].plot(r.t, r.measured_trolley_angle, ",", alpha=0.5, label=f"{label} sensor")
        if r.estimated_trolley_angle is not None:
            ax[2].plot(r.t, r.estimated_trolley_angle, "-.", lw=0.8, label=f"{label} estimate")
        ax[1].plot(r.t, r.trolley_velocity, label=label)
        ax[2].plot(r.t, r.trolley_angle, label=f"{label} trolley")
        ax[2].plot(r.t, r.gantry_angle, "--", label=f"{label} gantry")
        ax[3].plot(r.t, r.trolley_force / 1e3, label=f"{label} trolley")
        ax[3].plot(r.t, r.gantry_force / 1e3, "--", label=f"{label} gantry")
        ax[4].plot(r.t, r.rope_length, label=label)
    ax[2].axhspan(-SWAY_BAND_RAD, SWAY_BAND_RAD, color="green", alpha=0.15, label="0.01 rad band")
    for a, ylabel in zip(
        ax,
        (
            "position [m]",
            "trolley speed [m/s]",
            "sway angle [rad]",
            "drive force [kN]",
            "rope length [m]",
            "load x - its final value [m]",
        ),
        strict=True,
    ):
        a.set_ylabel(ylabel)
        a.grid(True, alpha=0.3)
        a.legend(loc="upper right", fontsize=8)
    ax[-1].set_xlabel("time [s]")
    fig.suptitle(" vs ".join(label for label, _ in runs))
    fig.tight_layout()
    out_png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_png, dpi=90)
    plt.close(fig)
    return out_png


def report(bags: list[Path], out: Path) -> dict[str, Any]:
    """Metrics JSON and the plot for one bag or two overlaid; returns the metrics."""
    out.mkdir(parents=True, exist_ok=True)
    metrics = {}
    runs = []
    for bag in bags:
        run, _ = run_from_bag(bag)
        label = Path(bag).name
        metrics[label] = bag_metrics(bag)
        runs.append((label, run))
    (out / "metrics.json").write_text(to_json(metrics))
    plot(runs, out / "report.png")
    return metrics
