import math

import pytest
import yaml

from crane_bringup import graph, paths
from crane_bringup.scenario import (
    CancelAction,
    JoystickAction,
    MoveAction,
    ScenarioError,
    TimelineCursor,
    dump,
    load,
    parse,
)

INSTALLED = [
    "koper-demo",
    "koper-demo-windy",
    "paper-000",
    "paper-001",
    "paper-001-35m",
    "paper-001-lowering",
    "paper-001-wind",
    "offcentre-pickup",
    "manual-stop",
]


@pytest.mark.parametrize("name", INSTALLED)
def test_installed_scenarios_load_through_the_ament_index_and_validate(name):
    path = paths.scenario_path(name)
    assert path.parent.parent == paths.share_dir()
    scenario = load(path)
    graph.check_scenario_params(scenario, graph.graph_nodes())
    assert parse(yaml.safe_load(dump(scenario))).timeline == scenario.timeline


def test_timeline_actions_and_phases():
    s = parse(
        {
            "name": "x",
            "duration": 10.0,
            "timeline": [
                {"t": 0.0, "phase": "go", "joystick": {"trolley": 0.5}},
                {"t": 2.0, "phase": "move", "move_to": {"trolley_position": 5.0}},
                {"t": 4.0, "cancel": True},
            ],
        }
    )
    assert s.timeline[0].action == JoystickAction(trolley=0.5, enable=True)
    move = s.timeline[1].action
    assert isinstance(move, MoveAction) and math.isnan(move.rope_length)
    assert isinstance(s.timeline[2].action, CancelAction)
    assert s.phases() == [("go", 0.0, 2.0), ("move", 2.0, 10.0)]
    cursor = TimelineCursor(s)
    assert cursor.due(1.0) == [s.timeline[0].action]
    assert cursor.due(1.5) == []
    assert cursor.peek(3.0) == [move] and cursor.peek(3.0) == [move]  # hands nothing out
    assert cursor.due(10.0) == [move, s.timeline[2].action]
    assert cursor.peek(10.0) == []


@pytest.mark.parametrize(
    "doc, message",
    [
        ({"duration": 1.0}, "'name' and 'duration' are required"),
        ({"name": "x", "duration": 1.0, "shaper": {"kind": "zz"}}, "shaper.kind must be one of"),
        ({"name": "x", "duration": 1.0, "tmeline": []}, "unknown key(s) tmeline"),
        (
            {"name": "x", "duration": 5.0, "timeline": [{"t": 1.0, "joystick": {"trolley": 2.0}}]},
            "timeline[0].joystick.trolley = 2.0 is outside [-1.0, 1.0]",
        ),
        ({"name": "x", "duration": 5.0, "timeline": [{"t": 1.0}]}, "needs exactly one of"),
        (
            {
                "name": "x",
                "duration": 5.0,
                "timeline": [{"t": 2.0, "cancel": True}, {"t": 1.0, "cancel": True}],
            },
            "in time order",
        ),
    ],
)
def test_bad_scenarios_are_refused_naming_the_field(doc, message):
    with pytest.raises(ScenarioError) as err:
        parse(doc)
    assert message in str(err.value)


def test_scenario_params_are_checked_against_the_nodes_parameters():
    nodes = graph.graph_nodes()
    bad_name = parse({"name": "x", "duration": 1.0, "params": {"crane.trolley_mas": 1.0}})
    with pytest.raises(ScenarioError, match="no node has a parameter 'crane.trolley_mas'"):
        graph.check_scenario_params(bad_name, nodes)
    bad_value = parse({"name": "x", "duration": 1.0, "params": {"crane.payload_mass": -1.0}})
    with pytest.raises(ScenarioError, match="below the minimum"):
        graph.check_scenario_params(bad_value, nodes)


def test_run_params_reach_each_node_as_the_nodes_resolve_them(tmp_path):
    scenario = load(paths.scenario_path("paper-000")).with_shaper("zv")
    run_file = graph.write_run_params(tmp_path / "run.yaml", scenario, lockstep=True)
    nodes = {n.name: n for n in graph.graph_nodes()}
    files = [paths.default_params_file(), run_file]
    shaper = graph.resolve_values(nodes["shaper"], files)
    assert shaper["shaper.kind"] == "zv" and shaper["drive_mode"] == "force"
    assert shaper["crane.trolley_max_force"] == pytest.approx(20_000.0)
    plant = graph.resolve_values(nodes["plant"], files)
    assert plant["clock_mode"] == "lockstep" and plant["paused"] is True


def test_a_shorter_duration_drops_the_events_past_it_and_still_round_trips():
    s = load(paths.scenario_path("paper-000")).with_duration(12.0)
    assert [e.t for e in s.timeline] == [0.0, 5.0, 10.0]
    assert parse(yaml.safe_load(dump(s))).timeline == s.timeline
    with pytest.raises(ScenarioError, match="positive"):
        s.with_duration(-1.0)


def test_baselines_and_the_sway_control_override():
    doc = {
        "name": "b",
        "duration": 5.0,
        "shaper": {"kind": "zv"},
        "compare": {"sway_control": "off"},
        "initial": {"trolley_angle": 0.05, "trolley_rate": -0.01},
    }
    sc = parse(doc)
    assert sc.initial == {"trolley_angle": 0.05, "trolley_rate": -0.01}
    base = sc.baseline()
    # only the loop is named: the open-loop stages stay, the loop goes off
    assert (base.shaper_kind, base.planner_profile) == ("zv", sc.planner_profile)
    assert base.params["sway_control.mode"] == "off"
    # a baseline without anti-sway is without the closed loop too
    plain = parse({**doc, "compare": {"shaper": "none"}}).baseline()
    assert plain.shaper_kind == "none" and plain.params["sway_control.mode"] == "off"
    assert sc.with_sway_control("damping").params["sway_control.mode"] == "damping"
    with pytest.raises(ScenarioError, match="sway_control"):
        sc.with_sway_control("loose")
    with pytest.raises(ScenarioError, match="compare.sway_control"):
        parse({**doc, "compare": {"sway_control": "loose"}})
    # the sway is a plant's initial state, not a goal
    with pytest.raises(ScenarioError, match="trolley_angle"):
        parse({**doc, "timeline": [{"t": 0.0, "move_to": {"trolley_angle": 0.1}}]})
