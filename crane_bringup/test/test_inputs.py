"""Bad input is refused before any node starts: one line naming the file and the field,
exit code 2, the same from crane-bringup and crane-offline."""

from __future__ import annotations

from pathlib import Path

import pytest

from crane_bringup import bringup, graph, offline, paths
from crane_bringup.scenario import ScenarioError, parse

TOOLS = {"crane-bringup": bringup.main, "crane-offline": offline.main}


def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _scenario(tmp_path: Path, body: str) -> Path:
    return _write(tmp_path, "case.yaml", f"name: case\nduration: 5.0\n{body}")


CASES = {
    "move outside travel": (
        "timeline:\n  - {t: 0.5, move_to: {trolley_position: 80.0}}\n",
        None,
        "case.yaml: timeline[0].move_to.trolley_position = 80 m is outside the crane's "
        "limits [-17, 37]",
    ),
    "rope outside limits": (
        "timeline:\n  - {t: 0.5, move_to: {rope_length: 1.0}}\n",
        None,
        "move_to.rope_length = 1 m is outside the crane's limits [2, 50]",
    ),
    "initial outside travel": (
        "initial: {trolley_position: 99}\n",
        None,
        "case.yaml: initial.trolley_position = 99 m is outside the crane's limits [-17, 37]",
    ),
    "negative mass": (
        "",
        "/**:\n  ros__parameters:\n    crane.payload_mass: -5.0\n",
        "params.yaml: /**: crane.payload_mass = -5.0 kg is below the minimum 1.0 kg",
    ),
    "unknown key": (
        "",
        "/**:\n  ros__parameters:\n    crane.payload_mas: 5000.0\n",
        "no node has a parameter 'crane.payload_mas'",
    ),
    "flat file": (
        "",
        "crane.payload_mass: 20000.0\n",
        "'crane.payload_mass' is not a ROS params section; write '/**:'",
    ),
    "section of no node": (
        "",
        "/**/plnt:\n  ros__parameters:\n    sim.wind_force: 1.0\n",
        "section '/**/plnt' names no node (nodes: plant, shaper, trajectory, drive)",
    ),
    "parameter of another node": (
        "",
        "/**/shaper:\n  ros__parameters:\n    sim.wind_force: 1.0\n",
        "/**/shaper: no node has a parameter 'sim.wind_force' (nodes: shaper;",
    ),
}


@pytest.mark.parametrize("tool", TOOLS)
@pytest.mark.parametrize("case", CASES)
def test_bad_input_is_one_line_and_exit_code_2(tmp_path, capsys, tool, case):
    body, params, message = CASES[case]
    argv = [str(_scenario(tmp_path, body)), "--no-compare"]
    if params is not None:
        argv += ["--params", str(_write(tmp_path, "params.yaml", params))]
    assert TOOLS[tool](argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert err.startswith(f"{tool}: ")
    assert message in err


def test_the_installed_defaults_and_a_nested_file_pass(tmp_path):
    nodes = graph.graph_nodes()
    graph.check_params_file(paths.default_params_file(), nodes)
    nested = _write(
        tmp_path,
        "p.yaml",
        "/**:\n  ros__parameters:\n    use_sim_time: true\n    crane: {payload_mass: 20000.0}\n"
        "/**/plant:\n  ros__parameters:\n    sim.wind_force: 100.0\n",
    )
    graph.check_params_file(nested, nodes)


def test_limits_follow_the_scenarios_own_crane_parameters():
    data = {
        "name": "wide",
        "duration": 5.0,
        "params": {"crane.trolley_max": 90.0},
        "timeline": [{"t": 0.5, "move_to": {"trolley_position": 80.0}}],
    }
    graph.check_inputs(parse(data), None, paths.default_params_file())
    del data["params"]
    with pytest.raises(ScenarioError, match="outside the crane's limits"):
        graph.check_inputs(parse(data), None, paths.default_params_file())


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--real-time", "--rt-priority", "0"], "0 is outside SCHED_FIFO's 1 to 99"),
        (["--real-time", "--rt-priority", "high"], "'high' is not an integer"),
        (["--rt-priority", "10"], "--rt-priority is for --real-time and --interactive runs"),
    ],
)
def test_a_bad_rt_priority_is_refused_with_the_reason(args, message, capsys):
    with pytest.raises(SystemExit) as exit_info:
        bringup.parse_args(["paper-000", *args])
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize(
    ("rt_priority", "expected"),
    [
        (10, {"plant": 10, "drive": 10, "shaper": 9, "trajectory": 9}),
        (1, {"plant": 1, "drive": 1, "shaper": 1, "trajectory": 1}),  # 1 is FIFO's lowest
        (99, {"plant": 99, "drive": 99, "shaper": 98, "trajectory": 98}),
        (0, {"plant": 0, "drive": 0, "shaper": 0, "trajectory": 0}),  # the normal priority
    ],
)
def test_the_loops_own_path_runs_one_priority_above_the_reference_stages(rt_priority, expected):
    names = [n.name for n in graph.graph_nodes()]
    assert {n: graph.fifo_priority(n, rt_priority) for n in names} == expected


def test_an_rt_priority_is_taken_for_real_time_and_interactive_runs():
    assert bringup.parse_args(["paper-000", "--real-time", "--rt-priority", "99"]).rt_priority == 99
    assert bringup.parse_args(["paper-000", "--interactive", "--rt-priority", "1"]).rt_priority == 1
    assert bringup.parse_args(["paper-000"]).rt_priority == 0
