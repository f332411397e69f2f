"""crane_common.ros.run: what every node's main() does before it spins."""

from __future__ import annotations

import subprocess
import sys

import pytest

pytestmark = pytest.mark.integration

# A node's main() as the stages have it, with an executor whose first spin reports the
# garbage collector's state and then ends the process as Ctrl-C would.
_MAIN = """
import gc
import rclpy.node
from crane_common import ros

class ReportingExecutor:
    context = None  # rclpy.ok() on the default context

    def add_node(self, node):
        pass

    def spin_once(self, timeout_sec=None):
        print("frozen", gc.get_freeze_count(), "counts", *gc.get_count(), flush=True)
        raise KeyboardInterrupt

ros.make_executor = lambda kind: ReportingExecutor()
ros.run(lambda: rclpy.node.Node("freeze_probe"))
"""


def test_a_node_spins_with_its_start_up_frozen_out_of_the_collector():
    """What start-up made (modules, classes, tables) is out of every later full collection,
    which walked it all in 16 to 18 ms and held a 500-Hz loop up for 8 steps."""
    run = subprocess.run([sys.executable, "-c", _MAIN], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    words = run.stdout.split()
    assert words[0] == "frozen" and int(words[1]) > 10_000, run.stdout  # rclpy alone is more
    # collected just before: no young collection since (1 in 100 at a random moment)
    assert words[2] == "counts" and [int(w) for w in words[4:6]] == [0, 0], run.stdout
    assert int(words[3]) < 200, run.stdout
