"""Envelope campaigns: one scenario run offline over a grid or a Latin hypercube of settings.

A campaign is a scenario, the settings it varies (``--vary NAME=VALUES``), optionally a
Latin-hypercube sample (``--sample lhs:N``) and a number of wind/sensor seeds per case. Each
case is one offline run of the same cores as the live graph (:func:`offline.run_case`, no
ROS graph, no DDS) and gives one row: every varied value, the seed, the run's metrics, its
wall time, the git revision, and its error if it raised. Rows are written one file per
case as they finish (so Ctrl-C keeps them and ``--resume`` runs only what is missing), then
gathered into ``results.parquet`` and ``results.csv``.

The cases run on Dask: a ``distributed.LocalCluster`` of worker processes by default, or
the scheduler given with ``--scheduler tcp://host:8786``; the code is the same for both, and
a case's metrics do not depend on where it ran, so the table is the same bit for bit.

NAME is anything a scenario can set: ``shaper.kind``, ``shaper.damping``,
``planner.profile``, ``planner.robust``, ``drive_mode``, ``duration``, ``initial.<field>``,
or a ROS parameter some node declares (``crane.payload_mass``, ``sim.wind_gust_std``,
``sim.rope_length_bias`` for a controllers' model with the wrong rope, ...).
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import signal
import subprocess
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass, replace
from itertools import product
from pathlib import Path
from typing import Any

import numpy as np

from crane_bringup.scenario import MoveAction, Scenario, ScenarioError

#: Names that set a field of the scenario itself; every other NAME is a ROS parameter.
SCENARIO_FIELDS = {
    "shaper.kind": "shaper_kind",
    "shaper.damping": "shaper_damping",
    "planner.profile": "planner_profile",
    "planner.robust": "planner_robust",
    "drive_mode": "drive_mode",
    "duration": "duration",
}
SEED_PARAMS = ("sim.wind_seed", "sim.sensor_seed")
CASES_DIR = "cases"


class SweepError(ValueError):
    """A campaign that cannot run; the message names what is wrong."""


@dataclass(frozen=True)
class Vary:
    """One varied setting: its values (a list or a range), or bounds for a hypercube."""

    name: str
    values: tuple[Any, ...] = ()
    bounds: tuple[float, float] | None = None  # with --sample lhs:N


def _scalar(text: str) -> Any:
    text = text.strip()
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def parse_vary(spec: str, lhs: bool = False) -> Vary:
    """``NAME=a,b,c`` (a list), ``NAME=lo:hi:n`` (n values from lo to hi) or, for a Latin
    hypercube, ``NAME=lo:hi`` (bounds).

    >>> parse_vary("shaper.kind=zv,zvd").values
    ('zv', 'zvd')
    >>> parse_vary("initial.rope_length=5:50:10").values[:3]
    (5.0, 10.0, 15.0)
    >>> parse_vary("sim.wind_gust_std=0:0.1", lhs=True).bounds
    (0.0, 0.1)
    """
    name, sep, values = spec.partition("=")
    name = name.strip()
    if not sep or not name:
        raise SweepError(f"--vary {spec!r}: expected NAME=VALUES")
    if not values.strip():
        raise SweepError(f"--vary {name}: no values")
    if ":" in values:
        parts = values.split(":")
        try:
            nums = [float(p) for p in parts]
        except ValueError:
            raise SweepError(f"--vary {name}={values}: a range is lo:hi:n of numbers") from None
        if lhs and len(nums) == 2:
            lo, hi = nums
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise SweepError(f"--vary {name}={values}: empty range (lo must be < hi)")
            return Vary(name, bounds=(lo, hi))
        if len(nums) != 3 or nums[2] != int(nums[2]) or nums[2] < 1:
            raise SweepError(f"--vary {name}={values}: a range is lo:hi:n with n >= 1 values")
        lo, hi, n = nums[0], nums[1], int(nums[2])
        if n > 1 and not lo < hi:
            raise SweepError(f"--vary {name}={values}: empty range (lo must be < hi)")
        return Vary(name, tuple(float(v) for v in np.linspace(lo, hi, n)))
    items = tuple(_scalar(v) for v in values.split(",") if v.strip())
    if not items:
        raise SweepError(f"--vary {name}: no values")
    return Vary(name, items)


@dataclass(frozen=True)
class Case:
    """One run of the campaign: its settings (NAME -> value) and its seed (None: the
    scenario's own)."""

    index: int
    settings: tuple[tuple[str, Any], ...]
    seed: int | None

    @property
    def case_id(self) -> str:
        """Stable over runs and machines: what --resume matches finished cases by."""
        key = json.dumps([list(self.settings), self.seed], sort_keys=True, default=str)
        return hashlib.sha256(key.encode()).hexdigest()[:16]


def plan_cases(
    varies: list[Vary], lhs_samples: int | None = None, seed: int = 0, seeds: int = 1
) -> list[Case]:
    """Every case: the grid of the listed values, crossed with the Latin-hypercube points
    of the bounded ones (``lhs_samples`` of them, from ``seed``), each with ``seeds`` wind
    and sensor seeds (1..seeds; with 1, the scenario's own)."""
    names = [v.name for v in varies]
    if len(set(names)) != len(names):
        raise SweepError(f"--vary names a setting twice: {', '.join(names)}")
    grid = [v for v in varies if v.bounds is None]
    bounded = [v for v in varies if v.bounds is not None]
    if bounded and not lhs_samples:
        raise SweepError(f"--vary {bounded[0].name}: bounds lo:hi need --sample lhs:N")
    points: list[dict[str, Any]] = [{}]
    if bounded:
        from scipy.stats import qmc

        unit = qmc.LatinHypercube(d=len(bounded), seed=seed).random(lhs_samples)
        bounds = [v.bounds for v in bounded if v.bounds is not None]
        lo = np.array([b[0] for b in bounds])
        hi = np.array([b[1] for b in bounds])
        points = [
            {v.name: float(x) for v, x in zip(bounded, row, strict=True)}
            for row in qmc.scale(unit, lo, hi)
        ]
    cases: list[Case] = []
    for combo in product(*(v.values for v in grid)):
        for point in points:
            settings = {**dict(zip([v.name for v in grid], combo, strict=True)), **point}
            ordered = tuple((n, settings[n]) for n in names)
            for s in range(1, seeds + 1) if seeds > 1 else [None]:
                cases.append(Case(len(cases), ordered, s))
    return cases


def case_scenario(base: Scenario, case: Case) -> Scenario:
    """The scenario of one case: its settings and seed applied to ``base`` (no baseline)."""
    sc = replace(base, compare={})
    params = dict(sc.params)
    initial = dict(sc.initial)
    for name, value in case.settings:
        if name == "shaper.kind":
            sc = sc.with_shaper(str(value))
        elif name == "duration":
            sc = sc.with_duration(float(value))
        elif name in SCENARIO_FIELDS:
            sc = replace(sc, **{SCENARIO_FIELDS[name]: value})
        elif name.startswith("initial."):
            initial[name.removeprefix("initial.")] = float(value)
        else:
            params[name] = value
    if case.seed is not None:
        params.update(dict.fromkeys(SEED_PARAMS, case.seed))
    return replace(sc, params=params, initial=initial)


def check_campaign(base: Scenario, cases: list[Case]) -> None:
    """Every case's scenario through the same checks as a run (names, ranges, limits), so a
    bad campaign fails before any case runs, with the setting named."""
    from crane_bringup import graph, paths

    if not cases:
        raise SweepError("the campaign has no cases")
    defaults = paths.default_params_file()
    seen: set[tuple[str, Any]] = set()
    for case in cases:
        # one check per distinct value is enough: the checks are per setting
        fresh = [s for s in case.settings if s not in seen]
        if not fresh and case.index > 0:
            continue
        seen.update(case.settings)
        label = ", ".join(f"{n}={v}" for n, v in case.settings)
        try:
            graph.check_inputs(case_scenario(base, case), None, defaults)
        except ScenarioError as exc:
            raise SweepError(f"case {label}: {exc}") from None


def git_revision(root: Path) -> str:
    try:
        out = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "--short=12", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
        )
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return out.stdout.strip() or "unknown"


#: Metric columns of a row, in order; NaN where a case has none (or it failed).
METRICS = (
    "peak_sway_rad",
    "residual_sway_rad",
    "settling_time_s",
    "arrival_error_m",
    "load_error_m",
    "move_duration_s",
    "peak_force_n",
    "peak_force_rate_n_s",
    "force_limit_steps",
    "moves_failed",
)


def _force_limit(sc: Scenario) -> float:
    """crane.trolley_max_force as the case runs it: its scenario's, else the defaults'."""
    if "crane.trolley_max_force" in sc.params:
        return float(sc.params["crane.trolley_max_force"])
    import yaml

    from crane_bringup import paths

    tree = yaml.safe_load(paths.default_params_file().read_text())
    return float(tree["/**"]["ros__parameters"]["crane.trolley_max_force"])


def case_metrics(trace: dict[str, np.ndarray], result: dict[str, Any], base: Scenario):
    """The row's metrics from an offline run: the whole run's sway, force and settling,
    the largest arrival error of any move phase (the suspension point at the phase's end),
    the load's distance from the last trolley target at the end, the moves' total
    duration, the largest force rate, the steps at the force limit and the moves that did
    not succeed."""
    run = result["metrics"]["run"]
    arrivals = [
        max(m["arrival_error_m"].values())
        for m in result["metrics"]["phases"].values()
        if m.get("arrival_error_m")
    ]
    goals = result["goals"]
    t = trace["t"]
    forces = [trace[k] for k in ("trolley_force", "gantry_force")]
    rates = [np.abs(np.diff(f)) / np.diff(t) for f in forces if len(f) > 1]
    f_max = max(np.max(np.abs(f)) for f in forces) if len(t) else 0.0
    limit = _force_limit(base)
    at_limit = int(np.count_nonzero(np.abs(trace["trolley_force"]) >= limit * (1 - 1e-9)))
    settle = run["settling_time_s"]
    # the load (not the suspension point: a loop holding it in wind leans the rope) against
    # the last trolley target of the run, at the run's end
    targets = [
        e.action.trolley_position
        for e in base.timeline
        if isinstance(e.action, MoveAction) and math.isfinite(e.action.trolley_position)
    ]
    load_error = abs(trace["load_position"][-1] - targets[-1]) if targets else math.nan
    return {
        "peak_sway_rad": run["peak_sway_rad"],
        "residual_sway_rad": run["residual_sway_rad"],
        "settling_time_s": math.nan if settle is None else settle,
        "arrival_error_m": max(arrivals) if arrivals else math.nan,
        "load_error_m": float(load_error),
        "move_duration_s": float(sum(g.get("duration", 0.0) or 0.0 for g in goals)),
        "peak_force_n": float(f_max),
        "peak_force_rate_n_s": float(max(np.max(r) for r in rates)) if rates else math.nan,
        "force_limit_steps": at_limit,
        "moves_failed": sum(1 for g in goals if not g.get("success")),
    }


def run_one(base: Scenario, case: Case, revision: str) -> dict[str, Any]:
    """One case, as a row; an exception is a row with its error, never a lost campaign."""
    from crane_bringup.offline import run_case

    row: dict[str, Any] = {"case": case.index, "case_id": case.case_id}
    row.update(dict(case.settings))
    row["seed"] = case.seed
    started = time.perf_counter()
    try:
        sc = case_scenario(base, case)
        trace, result = run_case(sc)
        row.update(case_metrics(trace, result, sc))
        row["error"] = ""
    except Exception as exc:  # whatever a case raises, the row records it
        row.update(dict.fromkeys(METRICS, math.nan))
        row["error"] = f"{type(exc).__name__}: {exc}"
    row["wall_s"] = time.perf_counter() - started
    row["revision"] = revision
    return row


# --- running a campaign ---------------------------------------------------------------


@dataclass
class CampaignRun:
    """What one invocation did: cases planned, found finished, run now, failed."""

    planned: int
    already_done: int = 0
    ran: int = 0
    failed: int = 0
    interrupted: bool = False
    startup_s: float = 0.0  # wall time to a ready cluster with the cores imported
    finish_s: float = 0.0  # wall time to close the cluster and write the table


def finished_rows(out: Path) -> dict[str, dict[str, Any]]:
    """The rows on disk, by case id."""
    rows = {}
    for path in sorted((out / CASES_DIR).glob("*.json")):
        row = json.loads(path.read_text())
        rows[row["case_id"]] = row
    return rows


def _write_row(out: Path, row: dict[str, Any]) -> None:
    from crane_bringup.metrics import to_json

    path = out / CASES_DIR / f"{row['case_id']}.json"
    tmp = path.with_suffix(".tmp")
    tmp.write_text(to_json(row, indent=None))
    tmp.replace(path)  # whole or absent: a Ctrl-C never leaves half a row


def run_campaign(
    base: Scenario,
    cases: list[Case],
    out: Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    progress: bool = True,
    description: dict[str, Any] | None = None,
) -> CampaignRun:
    """Run every case not on disk yet, on Dask (a LocalCluster of ``workers`` processes, or
    the cluster at ``scheduler``), writing each row as it finishes; then gather the table.

    A case whose worker dies is retried on another (Dask's ``retries``); a case that raises
    is a row with its error. Ctrl-C keeps every finished row and re-raises
    KeyboardInterrupt after gathering them.
    """
    from crane_bringup.metrics import to_json

    out = Path(out)
    done = finished_rows(out) if (out / CASES_DIR).is_dir() else {}
    if done and not resume:
        raise SweepError(f"{out} holds {len(done)} finished cases already; --resume finishes it")
    (out / CASES_DIR).mkdir(parents=True, exist_ok=True)
    if description is not None:
        (out / "campaign.json").write_text(to_json(description))
    todo = [c for c in cases if c.case_id not in done]
    status = CampaignRun(planned=len(cases), already_done=len(cases) - len(todo))
    if todo:
        try:
            _run_on_dask(base, todo, out, status, workers, scheduler, progress)
        except KeyboardInterrupt:
            status.interrupted = True
    writing = time.perf_counter()
    write_table(out)
    status.finish_s += time.perf_counter() - writing
    if status.interrupted:
        raise KeyboardInterrupt(status)
    return status


# Dask's workers sample their task thread's stack every 10 ms for the dashboard's profile,
# which a campaign never shows (the local cluster has no dashboard). Off, two local workers
# ran 5.2 cases/s against 4.1 with it, side by side in one run (paper-000, 10 s cases).
LOCAL_DASK_CONFIG = {"distributed.worker.profile.enabled": False}


def _run_on_dask(base, todo, out, status, workers, scheduler, progress) -> None:
    # the clock starts before Dask is imported: a fixed cost of the start, not of the cases
    # (the first campaign of a process took about 0.4 s more between start and close)
    started = time.perf_counter()
    import dask
    from distributed import Client, LocalCluster, as_completed
    from tqdm import tqdm

    revision = git_revision(Path(__file__).resolve().parent)
    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        with _sigint_ignored(), dask.config.set(LOCAL_DASK_CONFIG):
            cluster = LocalCluster(
                n_workers=workers or _cores(),
                threads_per_worker=1,  # numpy in one thread per process: the cores are the unit
                processes=True,
                dashboard_address=None,
            )
        client = Client(cluster)
    client.run(_warm_up)  # every worker imports the cores before the clock of any case
    status.startup_s = time.perf_counter() - started
    bar = tqdm(
        total=status.planned,
        initial=status.already_done,
        unit="case",
        disable=not progress,
        mininterval=1.0,  # a redraw a second at most (into a log file too)
    )
    try:
        futures = [
            client.submit(run_one, base, case, revision, key=f"case-{case.case_id}", retries=2)
            for case in todo
        ]
        for future in as_completed(futures):
            row = future.result()
            _write_row(out, row)
            status.ran += 1
            status.failed += bool(row["error"])
            bar.update(1)
            bar.set_postfix(failed=status.failed)
    finally:
        bar.close()
        closing = time.perf_counter()
        client.close()
        if cluster is not None:
            cluster.close()
        status.finish_s = time.perf_counter() - closing


@contextlib.contextmanager
def _sigint_ignored() -> Iterator[None]:
    """SIGINT ignored while the local cluster's processes start, so that they inherit it.

    A terminal's Ctrl-C goes to the whole process group. The nannies and workers then each
    raised KeyboardInterrupt and printed their tracebacks while this process was closing
    them; now only this process sees it, keeps the finished rows and closes the cluster in
    order. (An ignored signal stays ignored across exec; a nanny's restarted worker
    inherits it from the nanny.)
    """
    if threading.current_thread() is not threading.main_thread():
        yield  # signal handlers belong to the main thread; nothing to change elsewhere
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def _warm_up() -> None:
    import crane_bringup.offline  # noqa: F401 - the import is the point


def _cores() -> int:
    import os

    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def load_table(out: Path):
    """The campaign's rows as a pandas DataFrame, in case order."""
    import pandas as pd

    rows = list(finished_rows(Path(out)).values())
    if not rows:
        raise SweepError(f"{out}: no finished cases")
    table = pd.DataFrame(rows).sort_values("case", kind="stable").reset_index(drop=True)
    for col in METRICS:  # null in JSON is a NaN metric
        if col in table:
            table[col] = pd.to_numeric(table[col])
    return table


def write_table(out: Path) -> None:
    if not any((out / CASES_DIR).glob("*.json")):
        return
    table = load_table(out)
    table.to_parquet(out / "results.parquet", index=False)
    table.to_csv(out / "results.csv", index=False)
