"""/diagnostics levels go out as the byte the field holds, 0 to 3 only."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from diagnostic_msgs.msg import DiagnosticStatus

from crane_common.ros import ERROR, OK, WARN, level_byte


@pytest.mark.parametrize("level", [0, 1, 2, 3, OK, WARN, ERROR])
def test_levels_become_the_status_byte(level):
    status = DiagnosticStatus(level=level_byte(level))
    assert status.level in (b"\x00", b"\x01", b"\x02", b"\x03")
    value = level[0] if isinstance(level, bytes) else level
    assert status.level == bytes([value])


@pytest.mark.parametrize("level", [-1, 4, 45, 129])
def test_an_invalid_level_is_refused(level):
    with pytest.raises(ValueError, match="0 \\(OK\\) .. 3 \\(STALE\\)"):
        level_byte(level)


def test_field_checks_accept_the_status():
    """With ROS_PYTHON_CHECK_FIELDS=1 rclpy checks every field's type on assignment."""
    code = (
        "from diagnostic_msgs.msg import DiagnosticStatus\n"
        "from crane_common.ros import level_byte\n"
        "DiagnosticStatus(level=level_byte(1), name='x', message='m')\n"
    )
    env = {**os.environ, "ROS_PYTHON_CHECK_FIELDS": "1"}
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    # the bare int the nodes used to pass is what the check refuses
    bare = code.replace("level_byte(1)", "1")
    done = subprocess.run([sys.executable, "-c", bare], env=env, capture_output=True, text=True)
    assert done.returncode != 0 and "'level' field must be of type 'bytes'" in done.stderr


def test_a_count_warns_only_while_it_recently_went_up():
    from crane_common.ros import RecentIncrease

    r = RecentIncrease(window_s=5.0)
    assert not r.update(0, 0.0)  # nothing counted yet
    assert r.update(3, 10.0)
    assert r.update(3, 14.9)
    assert not r.update(3, 15.1)  # no new count for the window: clear
    assert r.update(4, 20.0)  # a new one warns again


def test_the_cores_levels_are_the_message_levels():
    """crane_common.levels (the cores', plain ints) against diagnostic_msgs' own constants."""
    from crane_common import levels

    for name in ("OK", "WARN", "ERROR", "STALE"):
        assert level_byte(getattr(levels, name)) == getattr(DiagnosticStatus, name), name
