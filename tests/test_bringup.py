"""The whole graph as processes: bringup, bags read back independently, report, faults."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from crane_bringup.paths import MATH_DEFAULTS

# Whole graphs as processes (four to six each): under pytest-xdist they run one at a time on
# one worker (the group). Lockstep runs whose checks hold however slow the host is (the bag
# equals the offline run, step for step) are a second group, LOCKSTEP_GROUP.
pytestmark = [pytest.mark.integration, pytest.mark.xdist_group("process-graphs")]
# the closest xdist_group mark wins: a test's own takes it out of the module's group
LOCKSTEP_GROUP = pytest.mark.xdist_group("lockstep-graphs")

BIN = Path(sys.executable).parent
EXPECTED_TOPICS = {
    "/crane/trolley_state",
    "/crane/sway_angle",
    "/crane/drive_force",
    "/crane/joystick",
    "/crane/shaper/velocity_reference",
    "/crane/trajectory/velocity_reference",
    "/clock",
}


def _run(*args: str, timeout: float = 300.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(BIN / args[0]), *args[1:]],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=os.environ.copy(),
    )


def _counts_rosbags(bag: Path) -> dict[str, int]:
    from rosbags.rosbag2 import Reader

    with Reader(bag) as reader:
        return {c.topic: c.msgcount for c in reader.connections}


def _counts_mcap(bag: Path) -> dict[str, int]:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    counts: dict[str, int] = {}
    [mcap_file] = bag.glob("*.mcap")
    with mcap_file.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _schema, channel, _message, decoded in reader.iter_decoded_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            if channel.topic == "/crane/trolley_state":
                assert hasattr(decoded, "rope_length")  # decoded from the embedded schema
    return counts


@pytest.fixture(scope="module")
def paper000(tmp_path_factory):
    """One live lockstep run of paper-000 with ZVD, recorded, and the offline run beside it."""
    root = tmp_path_factory.mktemp("paper000")
    live = _run(
        "crane-bringup",
        "paper-000",
        "--shaper",
        "zvd",
        "--record",
        str(root / "live"),
        "--json",
        str(root / "live.json"),
    )
    assert live.returncode == 0, live.stdout + live.stderr
    offline = _run(
        "crane-offline",
        "paper-000",
        "--shaper",
        "zvd",
        "--record",
        str(root / "offline"),
        "--json",
        str(root / "offline.json"),
    )
    assert offline.returncode == 0, offline.stdout + offline.stderr
    return root, live


def test_live_bag_holds_every_topic_readable_by_rosbags_and_mcap(paper000):
    root, _ = paper000
    bag = root / "live"
    by_rosbags = _counts_rosbags(bag)
    by_mcap = _counts_mcap(bag)
    assert EXPECTED_TOPICS <= set(by_rosbags)
    assert {t: by_mcap[t] for t in EXPECTED_TOPICS} == {t: by_rosbags[t] for t in EXPECTED_TOPICS}
    _assert_one_message_per_step(by_rosbags)


def _assert_one_message_per_step(counts: dict[str, int], duration_s: int = 30) -> None:
    """At 100 Hz: one message per step, t = 0 .. duration_s, on every control topic (the
    plant holds at the end, pause_at); the joystick of the step after the last may be out."""
    steps = 100 * duration_s + 1
    # every topic's count in the message: which topics lost what tells where it was lost
    counted = {t: counts.get(t) for t in sorted(EXPECTED_TOPICS - {"/crane/joystick"})}
    assert all(n == steps for n in counted.values()), (steps, counted)
    assert steps <= counts["/crane/joystick"] <= steps + 1


def test_summary_and_report_metrics_are_within_bounds(paper000, tmp_path):
    root, live = paper000
    assert "graph connected" in live.stdout and "whole run" in live.stdout
    summary = json.loads((root / "live.json").read_text())
    # The stepping is part of the run's wall time (bench_graph's throughput figure).
    walls = summary["paper-000"]
    assert 0.0 < walls["stepping_wall_s"] < walls["wall_s"]
    assert "s of it stepping" in live.stdout
    # Lockstep answers every step; the plant's own counters came back with the pause.
    timing = walls["timing"]
    assert timing["steps"] == 3001 and timing["missed_steps"] == 0
    assert isinstance(timing["late_steps"], int)
    assert timing["real_time_factor"] == pytest.approx(30.0 / walls["stepping_wall_s"])
    assert "  timing: 3001 steps, " in live.stdout
    run = summary["paper-000"]["metrics"]["run"]
    # Paper 000 Section 3 with ZVD at the force-mode frequency: sway peaks in the tens of
    # mrad and is gone after the stop; the drive never exceeds F = 20 kN.
    assert 0.02 < run["peak_sway_rad"] < 0.06
    assert run["residual_sway_rad"] < 1e-3
    assert run["peak_force_n"] <= 20_000.0 * (1 + 1e-9)
    report = _run("crane-bag", "report", str(root / "live"), "--out", str(tmp_path / "r"))
    assert report.returncode == 0, report.stderr
    metrics = json.loads((tmp_path / "r" / "metrics.json").read_text())["live"]
    assert metrics["run"]["residual_sway_rad"] == pytest.approx(run["residual_sway_rad"])
    assert (tmp_path / "r" / "report.png").stat().st_size > 10_000


def test_offline_run_agrees_with_the_live_lockstep_run(paper000):
    root, _ = paper000
    from crane_bringup.report import run_from_bag

    live, _ = run_from_bag(root / "live")
    offline, _ = run_from_bag(root / "offline")
    n = min(len(live.t), len(offline.t))
    assert n >= 3001
    import numpy as np

    for field in ("trolley_position", "trolley_velocity", "trolley_angle", "trolley_force"):
        # The same cores, the same inputs, the same times: the same bits.
        np.testing.assert_array_equal(
            getattr(live, field)[:n], getattr(offline, field)[:n], err_msg=field
        )


def test_a_real_time_run_reports_its_late_steps_and_real_time_factor(tmp_path):
    run = _run(
        "crane-bringup", "paper-000", "--real-time", "--duration", "3", "--no-compare",
        "--json", str(tmp_path / "s.json"),
    )  # fmt: skip
    assert run.returncode == 0, run.stdout + run.stderr
    timing = json.loads((tmp_path / "s.json").read_text())["paper-000"]["timing"]
    assert 300 <= timing["steps"] <= 301  # 0..3 s at 100 Hz (t = 0 may precede the start)
    assert isinstance(timing["late_steps"], int)  # the plant's count, read after the pause
    assert 0.8 < timing["real_time_factor"] < 1.02  # the wall clock, not lockstep's speed
    # the plant's own loop delay: a drive's answer takes some time, and far less than a
    # 10-ms period unless the machine stalls
    assert 0.0 < timing["loop_delay_p99_ms"] < 100.0
    assert f"loop delay p99 {timing['loop_delay_p99_ms']:.2f} ms" in run.stdout
    troubled = timing["late_steps"] or timing["missed_steps"] or timing["real_time_factor"] < 0.98
    assert ("WARNING" in run.stdout) == bool(troubled), run.stdout


@LOCKSTEP_GROUP
def test_koper_demo_runs_in_lockstep_with_its_baseline(tmp_path):
    out = _run(
        "crane-bringup",
        "koper-demo",
        "--duration",
        "13",  # inside the first phase (hoist-from-ship, 0-14 s): what the test reads
        "--record",
        str(tmp_path / "koper"),
        "--json",
        str(tmp_path / "k.json"),
    )
    assert out.returncode == 0, out.stdout + out.stderr
    summary = json.loads((tmp_path / "k.json").read_text())
    assert set(summary) == {"koper-demo", "koper-demo-baseline"}
    hoist = summary["koper-demo"]["metrics"]["phases"]["hoist-from-ship"]
    assert hoist["samples"] > 1000
    for bag in (tmp_path / "koper", tmp_path / "koper-baseline"):
        assert EXPECTED_TOPICS <= set(_counts_rosbags(bag))


def _start_bringup(
    tmp_path: Path, *extra: str, scenario: str = "paper-000"
) -> tuple[subprocess.Popen, dict[str, int]]:
    proc = subprocess.Popen(
        [str(BIN / "crane-bringup"), scenario, "--no-compare", *extra],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # without the tests' own OPENBLAS_NUM_THREADS (conftest.py): bringup sets it
        env={k: v for k, v in os.environ.items() if k not in MATH_DEFAULTS},
        start_new_session=True,  # its own process group, as a terminal's job is
    )
    deadline = time.monotonic() + 60
    for line in proc.stdout:
        match = re.search(r"scenario clock started \((.*)\)", line)
        if match:
            return proc, {k: int(v) for k, v in (p.split("=") for p in match.group(1).split())}
        assert time.monotonic() < deadline, "bringup never started the scenario"
    raise AssertionError(f"bringup ended early: {proc.wait()} {proc.stderr.read()}")


def _watch_states(ros_context, name: str, on_state):
    """A node of the test's own on ``/crane/trolley_state``; returns it and its executor."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from crane_common.ros import CONTROL_QOS
    from crane_interfaces.msg import TrolleyState

    node = Node(name, context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    node.create_subscription(TrolleyState, "/crane/trolley_state", on_state, CONTROL_QOS)
    return node, executor


@pytest.mark.parametrize(
    ("victim", "duration", "record"),
    # the drive is killed once, with --duration 12: the same quick stop as with the full
    # scenario, and the scenario's end lands before the crane is at rest (pause_at lifted);
    # a second full-length drive case cost 40 s of the suite's 10 min for nothing more.
    # The bag after a kill is checked with the plant and the drive killed; recording the
    # other two (whose stops run longest) only slowed them by a quarter.
    [
        ("plant", None, True),
        ("shaper", None, False),
        ("trajectory", None, False),
        ("drive", "12", True),
    ],
)
def test_a_node_killed_mid_move_is_named_and_the_crane_stops(
    tmp_path, victim, duration, record, ros_context, spin_until
):
    """paper-001's 40 m move, each node SIGKILLed at cruise (2 m/s); see README Reliability.

    With ``--duration 12`` the scenario ends 2 to 3 s after the kill, before the crane can
    be at rest: the stop still plays out (the plant's pause_at is lifted).
    """
    from crane_bringup.supervisor import pid_alive

    bag, summary = tmp_path / "bag", tmp_path / "summary.json"
    extra = ("--duration", duration) if duration else ()
    extra += ("--record", str(bag)) if record else ()
    seen = {"v": 0.0, "x": -15.0}
    # The watcher first: it matches the plant while the graph connects. Made after the
    # scenario clock started, it could match too late for the 12-s run's short cruise
    # (the drive case once failed so, with start-up 2 s shorter).
    node, executor = _watch_states(
        ros_context,
        "kill_watch",
        lambda m: seen.update(v=m.trolley_velocity, x=m.trolley_position),
    )
    # The cruise runs from x = -5.8 m (t = 9.8 s) to 15.8 m (t = 20.6 s). Without the shaper
    # the move goes on to its end, so the shaper is killed late in it: 7 s less to run.
    kill_from_m = 8.0 if victim == "shaper" else -15.0
    try:
        proc, pids = _start_bringup(tmp_path, "--json", str(summary), *extra, scenario="paper-001")
        # at cruise (2 m/s): the move is sway-free there; see the README for a kill while
        # the move is still accelerating
        assert spin_until(executor, lambda: seen["v"] > 1.995 and seen["x"] > kill_from_m, 60.0), (
            "the move never cruised"
        )
        os.kill(pids[victim], signal.SIGKILL)
        out, err = proc.communicate(timeout=200)
    finally:
        executor.shutdown()
        node.destroy_node()
    assert proc.returncode == 1, out + err
    assert f"{victim} died" in err
    for name, pid in pids.items():  # nothing left behind
        assert not pid_alive(pid), name
    if record:
        info = _run("crane-bag", "info", str(bag), "--json")
        assert info.returncode == 0, info.stderr
        assert json.loads(info.stdout)["topics"]["/crane/trolley_state"]["count"] > 100
    if victim == "plant":  # the crane itself is gone: nothing to stop, the run ends there
        assert "fault stop" not in err
        return
    stop = json.loads(summary.read_text())["paper-001"]["fault_stop"]
    assert "fault stop: at rest" in err
    assert stop["at_rest"], stop
    assert -17.0 < stop["trolley_position_m"] < 37.0
    if victim == "drive":
        # The drives' quick stop on their own ramps: safe, not sway-free (about a / g).
        assert stop["peak_sway_rad"] < 0.1
    else:
        # The drive's sway-free stop (trajectory lost) or the move ends on its own (shaper).
        assert stop["residual_sway_rad"] < 0.01, stop
    if victim == "shaper":
        assert stop["trolley_position_m"] == pytest.approx(25.0, abs=0.01)


def test_a_recorder_stalled_for_a_second_loses_nothing(tmp_path, ros_context, spin_until):
    """The recorder is outside the lockstep ring: stopped (SIGSTOP) for 1 s while the ring
    steps at full speed (~400 steps/s), it still gets every message, because the publishers
    keep 1000 (CONTROL_PUB_QOS; with 100 it lost about 280 of each topic's 3001).

    15 s simulated: the stall starts at about 2 s and covers at most 5 s of it, so the ring
    steps on after the recorder is back."""
    bag = tmp_path / "bag"
    seen = [0]
    node, executor = _watch_states(  # first: matched while the graph connects
        ros_context, "stall_watch", lambda m: seen.__setitem__(0, seen[0] + 1)
    )
    try:
        proc, pids = _start_bringup(tmp_path, "--record", str(bag), "--duration", "15")
        assert spin_until(executor, lambda: seen[0] > 200, 60.0), "the ring never stepped"
        os.kill(pids["recorder"], signal.SIGSTOP)
        try:
            time.sleep(1.0)  # the injected fault is a 1 s stall: a fixed length, not a wait
        finally:
            os.kill(pids["recorder"], signal.SIGCONT)
        out, err = proc.communicate(timeout=200)
    finally:
        executor.shutdown()
        node.destroy_node()
    assert proc.returncode == 0, out + err
    _assert_one_message_per_step(_counts_rosbags(bag), duration_s=15)


def test_recorder_killed_with_sigkill_leaves_a_readable_bag(tmp_path):
    bag = tmp_path / "bag"
    proc, pids = _start_bringup(tmp_path, "--record", str(bag))
    # Let it record past a few flushes (1 s wall each), then kill it without warning.
    mcap_files = []
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        mcap_files = list(bag.glob("*.mcap"))
        if mcap_files and mcap_files[0].stat().st_size > 200_000:
            break
        time.sleep(0.2)
    os.kill(pids["recorder"], signal.SIGKILL)
    proc.communicate(timeout=60)
    assert proc.returncode == 1
    assert not (bag / "metadata.yaml").exists()
    info = _run("crane-bag", "info", str(bag), "--json")
    assert info.returncode == 0, info.stderr
    data = json.loads(info.stdout)
    assert not data["closed_cleanly"]
    assert data["topics"]["/crane/trolley_state"]["count"] > 100
    recovered = _run("crane-bag", "recover", str(bag), str(tmp_path / "clean"))
    assert recovered.returncode == 0, recovered.stderr
    counts = _counts_rosbags(tmp_path / "clean")
    assert counts["/crane/trolley_state"] == data["topics"]["/crane/trolley_state"]["count"]


@pytest.mark.parametrize(
    "mode",
    [("--lockstep",), ("--real-time", "--rt-priority", "10")],
    ids=["lockstep", "real-time-rt-priority"],
)
def test_ctrl_c_to_the_whole_group_stops_every_node_cleanly(tmp_path, mode):
    """What a terminal does: SIGINT to every process of the job at once (the bringup then
    sends its own SIGINT to each node too). Before, nodes aborted inside the EventsExecutor
    ("Fatal Python error: Aborted") and the recorder could die inside bag.close().

    The real-time run asks for SCHED_FIFO for its stages (``--rt-priority``): they have it
    where this machine grants it (as root, say), the plant and the drive one priority
    above the shaper and the trajectory node, the recorder never; where it is refused,
    bringup says so and the run goes on."""
    from crane_bringup.supervisor import runs_fifo

    bag, logs = tmp_path / "bag", tmp_path / "logs"
    proc, pids = _start_bringup(
        tmp_path, *mode, "--record", str(bag), "--keep-logs", str(logs), scenario="koper-demo"
    )
    fifo = {name: runs_fifo(pid) for name, pid in pids.items()}
    priorities = {name: os.sched_getparam(pid).sched_priority for name, pid in pids.items()}
    # each node's environment, checked once the group has stopped (a failed check must not
    # leave the graph running)
    environs = {
        n: Path(f"/proc/{pid}/environ").read_bytes().split(b"\0") for n, pid in pids.items()
    }
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:  # mid-run: the bag has its first flushes
        mcap_files = list(bag.glob("*.mcap"))
        if mcap_files and mcap_files[0].stat().st_size > 100_000:
            break
        time.sleep(0.1)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted; every node stopped" in err
    node_logs = sorted(logs.glob("*-logs/*.log"))
    assert {p.stem for p in node_logs} == {"plant", "shaper", "trajectory", "drive", "recorder"}
    for log in node_logs:
        text = log.read_text()
        for bad in ("Traceback", "Fatal Python error", "terminate called", "Error"):
            assert bad not in text, f"{log.name}: {bad}\n{text[-2000:]}"
    assert (bag / "metadata.yaml").exists()
    info = _run("crane-bag", "info", str(bag), "--json")
    assert info.returncode == 0, info.stderr
    data = json.loads(info.stdout)
    assert data["closed_cleanly"]
    assert data["topics"]["/crane/trolley_state"]["count"] > 0  # what came before the stop
    for name, environ in environs.items():  # bringup gave each node the math defaults
        assert all(f"{k}={v}".encode() in environ for k, v in MATH_DEFAULTS.items()), name
    stages = {"plant", "shaper", "trajectory", "drive"}
    assert stages <= set(fifo)
    asked = "--rt-priority" in mode
    granted = asked and _fifo_granted()
    if granted:
        assert {n for n, on in fifo.items() if on} == stages, fifo
        # the loop's own path above the reference stages (crane_bringup.graph.fifo_priority)
        assert {n: priorities[n] for n in stages} == {
            "plant": 10, "drive": 10, "shaper": 9, "trajectory": 9
        }, priorities  # fmt: skip
    else:
        assert not any(fifo.values()), fifo
    assert ("refused SCHED_FIFO" in err) == (asked and not granted)


def _fifo_granted() -> bool:
    """Whether this machine lets a process of ours ask for SCHED_FIFO at priority 10."""
    ask = "import os; os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(10))"
    return subprocess.run([sys.executable, "-c", ask], capture_output=True).returncode == 0


@pytest.mark.parametrize("damage", ["truncate", "garbage", "missing", "corrupt"])
def test_damaged_bags_give_a_clear_error_naming_the_file(paper000, tmp_path, damage):
    root, _ = paper000
    bag = tmp_path / "bag"
    bag.mkdir()
    [source] = (root / "live").glob("*.mcap")
    target = bag / source.name
    if damage == "truncate":
        data = source.read_bytes()
        target.write_bytes(data[:8] + b"\x05" + data[9:40])  # a bogus record after the magic
    elif damage == "corrupt":
        data = bytearray(source.read_bytes())
        for i in range(2000, len(data) - 2000, 97):  # scribble over records and lengths
            data[i] = 0xFF
        target.write_bytes(bytes(data))
    elif damage == "garbage":
        target.write_bytes(b"this is not an mcap file at all" * 10)
    else:
        bag = tmp_path / "nothing-here"
    for command in ("info", "report"):
        out = _run("crane-bag", command, str(bag))
        assert out.returncode == 2, (command, out.stdout, out.stderr)
        assert "Traceback" not in out.stderr
        assert str(bag) in out.stderr


def test_a_bag_cut_in_the_middle_is_read_up_to_the_cut_with_a_warning(paper000, tmp_path):
    root, _ = paper000
    bag = tmp_path / "bag"
    bag.mkdir()
    [source] = (root / "live").glob("*.mcap")
    data = source.read_bytes()
    # Cut at several places, so that some cuts fall inside a chunk, some inside an index.
    for fraction in (0.31, 0.5, 0.77):
        (bag / source.name).write_bytes(data[: int(len(data) * fraction)])
        out = _run("crane-bag", "info", str(bag), "--json")
        assert out.returncode == 0, (fraction, out.stderr)
    (bag / source.name).write_bytes(data[: len(data) // 2])
    out = _run("crane-bag", "info", str(bag), "--json")
    assert out.returncode == 0, out.stderr
    assert "not closed cleanly" in out.stderr and str(bag) in out.stderr
    counts = json.loads(out.stdout)["topics"]
    assert 100 < counts["/crane/trolley_state"]["count"] < 3001
    report = _run("crane-bag", "report", str(bag), "--out", str(tmp_path / "r"))
    assert report.returncode == 0, report.stderr


def test_invalid_live_parameters_are_refused_and_the_run_goes_on(tmp_path, ros_context, spin_until):
    """Set bad values on the running graph's nodes through their parameter services.

    An interactive (real-time) session, which runs until Ctrl-C: the run cannot end while
    the values are still being set, and the test ends it as soon as it has seen the plant
    step on."""
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient

    from crane_common.stamps import stamp_ns

    stamps = [-1]
    node, executor = _watch_states(
        ros_context, "param_poker", lambda m: stamps.__setitem__(0, stamp_ns(m.header.stamp))
    )
    bad = {
        "plant": [
            Parameter("crane.rope_min", value=-1.0),
            Parameter("crane.payload_mass", value=0.0),
        ],
        "shaper": [
            Parameter("shaper.kind", value="zvq"),
            Parameter("crane.trolley_mass", value=0.0),
        ],
        "trajectory": [Parameter("planner.profile", value="teleport")],
        "drive": [Parameter("drive_mode", value="torque")],
    }
    proc, _pids = _start_bringup(tmp_path, "--interactive")
    try:
        for name, params in bad.items():
            client = AsyncParameterClient(node, f"/crane/{name}")
            assert spin_until(executor, lambda c=client: c.services_are_ready(), 30.0), name
            future = client.set_parameters(params)
            assert spin_until(executor, future.done, 10.0), name
            results = future.result().results
            assert [r.successful for r in results] == [False] * len(params), name
            assert all(r.reason for r in results), name
            got = client.get_parameters([p.name for p in params])
            assert spin_until(executor, got.done, 10.0)
            values = [v for v in got.result().values]
            assert all(
                v.double_value != p.value and v.string_value != p.value
                for v, p in zip(values, params, strict=True)
            ), name
        # the nodes were unaffected: the plant steps on, a simulated second more
        last = stamps[0]
        assert last > 0, "no state came while the values were set"
        assert spin_until(executor, lambda: stamps[0] >= last + 1_000_000_000, 10.0)
        os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C ends an interactive session
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
        executor.shutdown()
        node.destroy_node()
    assert proc.returncode == 0, err  # and it ended normally, summary and all
    assert "whole run" in out


@LOCKSTEP_GROUP
def test_closed_loop_in_wind_live_lockstep_equals_offline_to_the_bit(tmp_path):
    """The loop on (positioning), a noisy 20 Hz camera with latency, gusts: live = offline."""
    from crane_bringup.bag import read_messages
    from crane_bringup.report import run_from_bag

    args = ("paper-001-wind", "--duration", "12", "--no-compare", "--record")
    live = _run("crane-bringup", *args, str(tmp_path / "live"))
    assert live.returncode == 0, live.stdout + live.stderr
    offline = _run("crane-offline", *args, str(tmp_path / "offline"))
    assert offline.returncode == 0, offline.stdout + offline.stderr
    a, _ = run_from_bag(tmp_path / "live")
    b, _ = run_from_bag(tmp_path / "offline")
    assert len(a.t) == len(b.t) >= 1201
    for field in (
        "trolley_position",
        "trolley_angle",
        "measured_trolley_angle",
        "estimated_trolley_angle",
        "trolley_force",
        "gantry_force",
    ):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field), err_msg=field)
    # the loop acted: its estimate is there and the camera's readings are held between frames
    statuses = [
        m.msg.status for m in read_messages(tmp_path / "live") if m.topic.endswith("/sway_angle")
    ]
    assert statuses.count(1) > 3 * statuses.count(0) > 0


@pytest.mark.parametrize("rate", ["5", "50"])
def test_replay_into_a_recorder_under_load_loses_nothing(paper000, tmp_path, rate):
    """crane-bag play waits for the recorder to match, keeps every message for a slow
    reader and ends only once all are acknowledged; the copy equals the original, field for
    field (byte for byte), with two busy processes competing for the two cores."""
    from crane_bringup.bag import read_messages

    root, _ = paper000
    original, copy = root / "live", tmp_path / "copy"
    recorder = subprocess.Popen(
        [str(BIN / "crane-record"), str(copy)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=os.environ.copy(),
    )
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(2)]
    try:
        play = _run("crane-bag", "play", str(original), "--rate", rate, timeout=300)
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()
        recorder.send_signal(signal.SIGINT)
        out, err = recorder.communicate(timeout=60)
    assert play.returncode == 0, play.stdout + play.stderr
    assert recorder.returncode == 0, err
    assert "warning" not in play.stderr
    played = int(re.search(r"played (\d+) messages", play.stdout).group(1))
    wrote = int(re.search(r"wrote (\d+) messages", out).group(1))

    def by_topic(bag: Path) -> dict[str, list[bytes]]:
        topics: dict[str, list[bytes]] = {}
        for m in read_messages(bag, raw=True):
            topics.setdefault(m.topic, []).append(bytes(m.msg))
        return topics

    want, got = by_topic(original), by_topic(copy)
    assert played == wrote == sum(len(v) for v in want.values())
    assert set(got) == set(want)
    for topic, messages in want.items():
        assert len(got[topic]) == len(messages), topic
        assert sorted(got[topic]) == sorted(messages), topic


def test_the_composed_graph_runs_the_same_steps_in_one_process(paper000, tmp_path):
    """crane-bringup --composed: the four stages in one process (crane-composed), the same
    run as the four processes', field for field, with every step recorded once."""
    from crane_bringup.report import run_from_bag

    root, _ = paper000
    bag = tmp_path / "composed"
    args = ("paper-000", "--shaper", "zvd", "--no-compare", "--composed", "--record", str(bag))
    composed = _run("crane-bringup", *args)
    assert composed.returncode == 0, composed.stdout + composed.stderr
    assert re.search(r"clock started \(recorder=\d+ graph=\d+\)", composed.stdout)
    a, _ = run_from_bag(root / "live")
    b, _ = run_from_bag(bag)
    for field in ("t", "trolley_position", "trolley_angle", "trolley_force", "rope_length"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field), err_msg=field)
    _assert_one_message_per_step(_counts_rosbags(bag))
