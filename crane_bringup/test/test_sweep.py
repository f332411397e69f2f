"""crane-sweep: campaign planning, bad input, and real Dask LocalCluster runs (no mocks)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from crane_bringup import sweep
from crane_bringup.scenario import variant
from crane_bringup.sweep import Case, SweepError, parse_vary, plan_cases
from crane_bringup.sweep_cli import main


def test_values_lists_ranges_and_bounds():
    assert parse_vary("shaper.kind=zv,zvd,ei").values == ("zv", "zvd", "ei")
    assert parse_vary("sim.wind_seed=1,2").values == (1, 2)
    assert parse_vary("initial.rope_length=5:50:10").values == pytest.approx(
        tuple(np.linspace(5, 50, 10))
    )
    assert parse_vary("x=3:3:1").values == (3.0,)
    assert parse_vary("x=0:1", lhs=True).bounds == (0.0, 1.0)


@pytest.mark.parametrize(
    "spec, message",
    [
        ("shaper.kind", "expected NAME=VALUES"),
        ("shaper.kind=", "no values"),
        ("x=5:1:4", "empty range"),
        ("x=1:5:0", "n >= 1"),
        ("x=a:b:3", "numbers"),
    ],
)
def test_a_bad_vary_is_refused_with_its_name(spec, message):
    with pytest.raises(SweepError, match=message):
        parse_vary(spec)


def test_the_grid_crosses_every_list_and_repeats_each_case_per_seed():
    cases = plan_cases(
        [parse_vary("shaper.kind=zv,zvd"), parse_vary("initial.rope_length=10,20,30")], seeds=2
    )
    assert len(cases) == 2 * 3 * 2
    assert [c.index for c in cases] == list(range(12))
    assert {c.seed for c in cases} == {1, 2}
    assert len({c.case_id for c in cases}) == 12  # ids tell every case apart
    assert cases[0].settings == (("shaper.kind", "zv"), ("initial.rope_length", 10))


def test_a_latin_hypercube_fills_each_stratum_once_and_repeats_from_its_seed():
    varies = [parse_vary("sim.wind_gust_std=0:1000", lhs=True), parse_vary("shaper.kind=zv")]
    cases = plan_cases(varies, lhs_samples=8, seed=3)
    values = sorted(dict(c.settings)["sim.wind_gust_std"] for c in cases)
    # one point in each of the 8 strata of [0, 1000]
    assert [int(v // 125) for v in values] == list(range(8))
    assert [c.case_id for c in plan_cases(varies, lhs_samples=8, seed=3)] == [
        c.case_id for c in cases
    ]
    with pytest.raises(SweepError, match="need --sample"):
        plan_cases(varies)


def test_a_case_sets_scenario_fields_initial_values_parameters_and_seeds():
    base = variant("paper-001-wind")
    case = Case(
        0,
        (
            ("shaper.kind", "ei"),
            ("initial.rope_length", 12.0),
            ("crane.payload_mass", 20000.0),
            ("duration", 20.0),
        ),
        seed=5,
    )
    sc = sweep.case_scenario(base, case)
    assert sc.shaper_kind == "ei" and sc.duration == 20.0
    assert sc.initial["rope_length"] == 12.0
    assert sc.params["crane.payload_mass"] == 20000.0
    assert sc.params["sim.wind_seed"] == sc.params["sim.sensor_seed"] == 5
    assert not sc.compare


@pytest.mark.parametrize(
    "args, message",
    [
        (["--vary", "sim.no_such=1,2"], "sim.no_such"),
        (["--vary", "crane.payload_mass=-5,1000"], "crane.payload_mass"),
        (["--vary", "initial.rope_length=5:1:3"], "empty range"),
        (["--vary", "shaper.kind=zv,zz"], "zz"),
    ],
)
def test_bad_campaigns_fail_before_any_case_runs(tmp_path, capsys, args, message):
    out = tmp_path / "c"
    assert main(["paper-000", *args, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("crane-sweep: ") and message in err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_a_scenario_that_does_not_parse_is_named(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nduration: -3\n")
    assert main([str(bad), "--vary", "shaper.kind=zv", "--out", str(tmp_path / "c")]) == 2
    assert "bad.yaml" in capsys.readouterr().err


def test_a_case_that_raises_is_a_row_with_its_error():
    base = variant("paper-000")
    row = sweep.run_one(base, Case(0, (("sim.wind_gust_std", -1.0),), None), "rev")
    assert "sim.wind_gust_std" in row["error"]
    assert all(math.isnan(row[m]) for m in sweep.METRICS)
    assert row["revision"] == "rev" and row["wall_s"] > 0


# --- real campaigns on a Dask LocalCluster ------------------------------------------------

SMALL = [
    *("--vary", "duration=2"),
    *("--vary", "shaper.kind=zv,zvd"),
    *("--vary", "sim.rope_length_bias=-0.1,0.1"),
]


def _metrics(out):
    table = sweep.load_table(out)
    return table[["case", "case_id", "shaper.kind", "sim.rope_length_bias", *sweep.METRICS]]


@pytest.mark.slow  # a Dask LocalCluster of worker processes
def test_two_workers_one_worker_and_a_resume_give_the_same_table(tmp_path, capsys):
    import pandas as pd

    one, two = tmp_path / "one", tmp_path / "two"
    args = ["paper-000", *SMALL, "--no-progress"]
    assert main([*args, "--workers", "2", "--out", str(two)]) == 0
    assert main([*args, "--workers", "1", "--out", str(one)]) == 0
    pd.testing.assert_frame_equal(_metrics(one), _metrics(two))  # bit for bit
    table = pd.read_parquet(two / "results.parquet")
    assert len(table) == 4 and not table["error"].astype(bool).any()
    assert (table["revision"] != "").all() and (table["wall_s"] > 0).all()
    assert len(pd.read_csv(two / "results.csv")) == 4
    # A run that was cut short: one case missing. --resume runs only that one.
    victim = sorted((two / "cases").glob("*.json"))[0]
    victim.unlink()
    assert main([*args, "--workers", "2", "--out", str(two)]) == 2  # not without --resume
    capsys.readouterr()
    assert main([*args, "--workers", "2", "--out", str(two), "--resume"]) == 0
    assert "ran 1 cases (3 were done already)" in capsys.readouterr().out
    pd.testing.assert_frame_equal(_metrics(one), _metrics(two))
    meta = json.loads((two / "campaign.json").read_text())
    assert meta["scenario"] == "paper-000" and len(meta["vary"]) == 3


@pytest.mark.slow  # a Dask LocalCluster of worker processes
def test_a_worker_killed_mid_campaign_loses_no_case(tmp_path, capsys):
    """SIGKILL one of the cluster's two worker processes once the first row is on disk: the
    nanny starts a new one, the dead worker's cases run again, every row is there and the
    metrics are those of an undisturbed one-worker run."""
    import os
    import signal
    import threading

    import pandas as pd
    from distributed import Client, LocalCluster

    from crane_bringup.supervisor import pid_alive

    args = [
        "paper-000",
        *("--vary", "duration=10"),
        *("--vary", "shaper.kind=zv,zvd,ei"),
        *("--vary", "sim.rope_length_bias=-0.1,0.1"),
        "--no-progress",
    ]
    killed, reference = tmp_path / "killed", tmp_path / "reference"
    rows_at_kill: list[int] = []
    stop = threading.Event()
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        # The test's own client is closed while the campaign runs, so that crane-sweep's is
        # the only one in this process, as it is for a user. With both open, the gather
        # of a row that the kill cut off once failed inside distributed instead of being
        # retried ("RuntimeError: <asyncio.locks.Event ...> is bound to a different event
        # loop", in a loaded make test).
        with Client(cluster) as client:
            victim = sorted(client.run(os.getpid).values())[0]

        def kill_after_the_first_row() -> None:
            cases = killed / "cases"
            while not stop.wait(0.01):  # the condition: a finished row on disk
                done = list(cases.glob("*.json")) if cases.is_dir() else []
                if done:
                    rows_at_kill.append(len(done))
                    os.kill(victim, signal.SIGKILL)
                    return

        watcher = threading.Thread(target=kill_after_the_first_row)
        watcher.start()
        try:
            code = main([*args, "--scheduler", cluster.scheduler_address, "--out", str(killed)])
        finally:
            stop.set()
            watcher.join()
        assert code == 0, capsys.readouterr().err
        assert rows_at_kill and rows_at_kill[0] < 6  # killed while cases were still to run
        assert not pid_alive(victim)
        with Client(cluster) as client:
            assert victim not in client.run(os.getpid).values()  # the nanny's new process
    assert main([*args, "--workers", "1", "--out", str(reference)]) == 0
    table = pd.read_parquet(killed / "results.parquet")
    assert len(table) == 6 and not table["error"].astype(bool).any()
    pd.testing.assert_frame_equal(_metrics(killed), _metrics(reference))


#: run argv[1:] with SIGINT at its default disposition (it survives the exec)
_DEFAULT_SIGINT_THEN_EXEC = (
    "import os, signal, sys; signal.signal(signal.SIGINT, signal.SIG_DFL); "
    "os.execv(sys.argv[1], sys.argv[1:])"
)


@pytest.mark.slow  # a Dask LocalCluster of worker processes
def test_ctrl_c_keeps_the_finished_cases_and_resume_runs_only_the_rest(tmp_path):
    """Ctrl-C as a terminal sends it (SIGINT to the whole process group) once the first row
    is on disk: exit 130, the rows kept, no worker's traceback; --resume runs the rest and
    leaves the finished rows as they were."""
    import os
    import signal
    import subprocess
    import sys
    from pathlib import Path

    import pandas as pd

    out = tmp_path / "c"
    args = [
        str(Path(sys.executable).parent / "crane-sweep"),
        "paper-000",
        *("--vary", "duration=10"),
        *("--vary", "shaper.kind=zv,zvd,ei"),
        *("--vary", "sim.rope_length_bias=-0.1,0.1"),
        *("--workers", "2", "--no-progress", "--out", str(out)),
    ]
    # SIGINT at its default first, as in a terminal's foreground job: a suite run in the
    # background of a non-interactive shell has it ignored, the child would inherit that
    # (Python keeps an ignored SIGINT ignored) and the campaign would run to its end
    job = [sys.executable, "-c", _DEFAULT_SIGINT_THEN_EXEC, *args]
    proc = subprocess.Popen(
        job, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
    )
    try:
        while proc.poll() is None and not list((out / "cases").glob("*.json")):
            try:
                proc.wait(timeout=0.02)  # the condition: a finished row on disk
            except subprocess.TimeoutExpired:
                pass
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    kept = {f.name: f.read_bytes() for f in (out / "cases").glob("*.json")}
    assert proc.returncode == 130, err
    assert f"interrupted; {len(kept)} of 6 cases on disk; --resume finishes" in err
    assert "Traceback" not in err
    assert 1 <= len(kept) < 6
    done = subprocess.run([*args, "--resume"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"ran {6 - len(kept)} cases ({len(kept)} were done already)" in done.stdout
    for name, data in kept.items():
        assert (out / "cases" / name).read_bytes() == data  # not run again
    table = pd.read_parquet(out / "results.parquet")
    assert len(table) == 6 and not table["error"].astype(bool).any()


@pytest.mark.slow  # a Dask LocalCluster of worker processes
def test_report_redraws_the_summary_and_the_shaper_plot(tmp_path, capsys):
    out = tmp_path / "c"
    args = ["paper-000", "--vary", "duration=2", "--vary", "shaper.kind=none,zvd"]
    args += ["--vary", "sim.rope_length_bias=0,0.2", "--workers", "2", "--no-progress"]
    assert main([*args, "--out", str(out)]) == 0
    capsys.readouterr()
    assert main(["report", str(out)]) == 0
    text = capsys.readouterr().out
    assert "4 cases, 0 failed" in text
    assert (out / "shaper_sensitivity.png").stat().st_size > 5_000
    assert (out / "heatmap_shaper.kind_sim.rope_length_bias.png").is_file()
