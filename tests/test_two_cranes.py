"""Two cranes in one ROS domain (/crane and /crane2) do not cross-talk.

Both graphs run at once in lockstep, each with another scenario; each bag's control topics
must equal, to the bit, the offline run of its own scenario, which no other crane can touch.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from crane_bringup.report import run_from_bag

# Lockstep, checked step for step against the offline run: it holds however slow the host
# is, so it runs beside the other process graphs (tests/test_bringup.py's LOCKSTEP_GROUP).
pytestmark = [pytest.mark.integration, pytest.mark.xdist_group("lockstep-graphs")]

BIN = Path(sys.executable).parent
CRANES = {"/crane": ("paper-000", "zvd"), "/crane2": ("paper-000", "none")}


def test_two_cranes_in_one_domain_run_as_if_alone(tmp_path):
    procs = {}
    for ns, (scenario, shaper) in CRANES.items():
        bag = tmp_path / ns.strip("/")
        procs[ns] = subprocess.Popen(
            [
                str(BIN / "crane-bringup"),
                scenario,
                "--shaper",
                shaper,
                "--namespace",
                ns,
                "--duration",
                "6",
                "--no-compare",
                "--record",
                str(bag),
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=os.environ.copy(),
        )
    for ns, proc in procs.items():
        out, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, f"{ns}: {out}\n{err}"
    for ns, (scenario, shaper) in CRANES.items():
        offline_bag = tmp_path / f"offline-{ns.strip('/')}"
        out = subprocess.run(
            [
                str(BIN / "crane-offline"),
                scenario,
                "--shaper",
                shaper,
                "--namespace",
                ns,
                "--duration",
                "6",
                "--no-compare",
                "--record",
                str(offline_bag),
            ],
            capture_output=True,
            text=True,
            timeout=120,
            env=os.environ.copy(),
        )
        assert out.returncode == 0, out.stderr
        live, _ = run_from_bag(tmp_path / ns.strip("/"))
        alone, _ = run_from_bag(offline_bag)
        n = len(alone.t)
        assert len(live.t) >= n
        for field in ("trolley_position", "trolley_angle", "trolley_force"):
            np.testing.assert_array_equal(
                getattr(live, field)[:n], getattr(alone, field)[:n], err_msg=f"{ns} {field}"
            )
    # And the two runs are really different (one shaped, one not).
    a, _ = run_from_bag(tmp_path / "crane")
    b, _ = run_from_bag(tmp_path / "crane2")
    n = min(len(a.t), len(b.t))
    assert np.max(np.abs(a.trolley_angle[:n] - b.trolley_angle[:n])) > 1e-3
