"""crane-offline as a user runs it: the scenario's metrics from the command's own JSON.

No ROS graph (the offline runner steps the same cores in one process), so these are not
in test_bringup's process-graph group and run beside it under pytest-xdist.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.integration

BIN = Path(sys.executable).parent


def _offline(tmp_path: Path, *args: str) -> dict:
    """Run crane-offline with ``args``; its JSON summary."""
    out = subprocess.run(
        [str(BIN / "crane-offline"), *args, "--json", str(tmp_path / "s.json")],
        capture_output=True,
        text=True,
        timeout=300.0,
        env=os.environ.copy(),
    )
    assert out.returncode == 0, out.stderr
    return json.loads((tmp_path / "s.json").read_text())


def test_unshaped_run_leaves_the_sway_the_shaper_removes(tmp_path):
    run = _offline(tmp_path, "paper-000", "--shaper", "none")["paper-000"]["metrics"]["run"]
    assert run["residual_sway_rad"] > 0.02


def test_koper_demo_move_arrives_within_a_centimetre_next_to_the_travel_limit(tmp_path):
    """The automatic move ends 2 m from trolley_min, inside the soft limit's braking zone."""
    summary = _offline(tmp_path, "koper-demo")
    travel = summary["koper-demo"]["metrics"]["phases"]["travel-to-truck"]
    assert max(travel["arrival_error_m"].values()) < 0.01
    assert travel["residual_sway_rad"] < 3e-3
    [goal] = summary["koper-demo"]["goals"]
    assert goal["status"] == "succeeded"
    baseline = summary["koper-demo-baseline"]["metrics"]["phases"]["travel-to-truck"]
    assert baseline["residual_sway_rad"] > 10 * travel["residual_sway_rad"]
