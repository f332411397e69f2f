"""The DDS and math defaults crane-bringup gives the processes it starts (crane_bringup.paths)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

import pytest

from crane_bringup.paths import (
    FASTDDS_PROFILE_VARS,
    fastdds_profile_file,
    use_dds_defaults,
    use_math_defaults,
)

NS = {"f": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}


def test_an_empty_environment_gets_localhost_discovery_and_the_installed_profile():
    env: dict[str, str] = {}
    use_dds_defaults(env)
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert env["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(fastdds_profile_file())
    assert fastdds_profile_file().is_file()


@pytest.mark.parametrize("var", FASTDDS_PROFILE_VARS)
def test_what_the_user_set_is_kept(var, tmp_path):
    own = str(tmp_path / "own.xml")
    env = {var: own, "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}
    use_dds_defaults(env)
    assert env == {var: own, "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}


def test_another_middleware_gets_no_fast_dds_profile():
    env = {"RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp"}
    use_dds_defaults(env)
    assert not any(var in env for var in FASTDDS_PROFILE_VARS)
    explicit = {"RMW_IMPLEMENTATION": "rmw_fastrtps_cpp"}
    use_dds_defaults(explicit)
    assert explicit["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(fastdds_profile_file())


def test_the_profile_is_the_default_participant_with_a_longer_start_up_announcement():
    root = ET.parse(fastdds_profile_file()).getroot()
    [participant] = root.findall("f:participant", NS)
    assert participant.get("is_default_profile") == "true"
    initial = participant.find("f:rtps/f:builtin/f:discovery_config/f:initialAnnouncements", NS)
    assert initial is not None
    count = int(initial.findtext("f:count", namespaces=NS))
    period_s = int(initial.findtext("f:period/f:sec", namespaces=NS)) + 1e-9 * int(
        initial.findtext("f:period/f:nanosec", namespaces=NS)
    )
    # longer than Fast DDS's own 5 x 0.1 s, so a participant started on a busy machine is
    # still announced to when the others are up; short enough to end within seconds
    assert 1.5 <= count * period_s <= 5.0


def test_every_writer_sends_a_heartbeat_every_half_second():
    """Fast DDS's 3-s default let a recorder stopped for 2 s lose messages: it asks for what
    it missed only at a heartbeat, by when the writers' 1000 samples had moved on."""
    root = ET.parse(fastdds_profile_file()).getroot()
    [writer] = root.findall("f:data_writer", NS)
    assert writer.get("is_default_profile") == "true"
    period = writer.find("f:times/f:heartbeatPeriod", NS)
    assert period is not None
    period_s = int(period.findtext("f:sec", namespaces=NS)) + 1e-9 * int(
        period.findtext("f:nanosec", namespaces=NS)
    )
    assert 0.05 <= period_s <= 0.5


def _env_with_profile(profile: str) -> dict[str, str]:
    """This environment with ``profile`` as the one Fast DDS profiles file."""
    env = dict(os.environ)
    for var in FASTDDS_PROFILE_VARS:
        env.pop(var, None)
    env["FASTRTPS_DEFAULT_PROFILES_FILE"] = profile
    return env


def _node_output(profile: str) -> str:
    """Start and stop one rclpy node with ``profile`` as Fast DDS's profiles file; return
    what it printed (Fast DDS logs its errors to stdout), without colours."""
    code = (
        "import rclpy; rclpy.init(); n = rclpy.create_node('dds_profile_check'); "
        "n.destroy_node(); rclpy.shutdown()"
    )
    done = subprocess.run(
        [sys.executable, "-c", code],
        env=_env_with_profile(profile),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    return re.sub(r"\x1b\[[0-9;]*m", "", done.stdout + done.stderr)


def test_fast_dds_loads_the_profile_without_an_error(tmp_path):
    assert "XMLPARSER" not in _node_output(str(fastdds_profile_file()))
    # the check sees a profile Fast DDS refuses
    bad = tmp_path / "bad.xml"
    bad.write_text(
        fastdds_profile_file().read_text().replace("<count>12</count>", "<count>x</count>")
    )
    refused = _node_output(str(bad))
    assert "XMLPARSER Error" in refused and "Error parsing participant profile" in refused


def test_the_profile_gives_a_silent_participant_up_within_seconds():
    root = ET.parse(fastdds_profile_file()).getroot()
    config = root.find("f:participant/f:rtps/f:builtin/f:discovery_config", NS)
    assert config is not None

    def seconds(tag: str) -> float:
        return int(config.findtext(f"f:{tag}/f:sec", namespaces=NS)) + 1e-9 * int(
            config.findtext(f"f:{tag}/f:nanosec", namespaces=NS)
        )

    lease, announce = seconds("leaseDuration"), seconds("leaseAnnouncement")
    # short against Fast DDS's 20 s; three announcements may go missing before it ends
    assert 3.0 * announce < lease <= 5.0


def test_a_killed_process_s_reader_is_given_up_after_the_lease(ros_context, spin_until):
    """A SIGKILLed process says nothing: its reader is dropped when its participant's lease
    (the profile's 4 s) runs out, not after Fast DDS's 20 s, so writers stop sending to it."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from std_msgs.msg import String

    code = (
        "import rclpy; from std_msgs.msg import String; rclpy.init(); "
        "n = rclpy.create_node('lease_victim'); "
        "n.create_subscription(String, '/lease_check', lambda m: None, 10); rclpy.spin(n)"
    )
    victim = subprocess.Popen(
        [sys.executable, "-c", code], env=_env_with_profile(str(fastdds_profile_file()))
    )
    node = Node("lease_watch", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    try:
        pub = node.create_publisher(String, "/lease_check", 10)
        assert spin_until(executor, lambda: pub.get_subscription_count() == 1, 30.0)
        victim.kill()
        victim.wait(timeout=10)
        killed = time.monotonic()
        assert spin_until(executor, lambda: pub.get_subscription_count() == 0, 10.0)
        assert time.monotonic() - killed > 2.0  # given up by the lease, not said goodbye
    finally:
        if victim.poll() is None:
            victim.kill()
        executor.shutdown()
        node.destroy_node()


def test_the_math_defaults_give_one_blas_thread_and_keep_what_the_user_set():
    env: dict[str, str] = {}
    use_math_defaults(env)
    assert env == {"OPENBLAS_NUM_THREADS": "1"}
    own = {"OPENBLAS_NUM_THREADS": "4"}
    use_math_defaults(own)
    assert own == {"OPENBLAS_NUM_THREADS": "4"}


def _threads_after_numpy(blas_threads: str | None) -> int:
    """Threads of a fresh python that imported numpy, with OPENBLAS_NUM_THREADS so."""
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    if blas_threads is None:
        use_math_defaults(env)
    else:
        env["OPENBLAS_NUM_THREADS"] = blas_threads
    out = subprocess.run(
        [sys.executable, "-c", "import os, numpy; print(len(os.listdir('/proc/self/task')))"],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    return int(out.stdout)


def test_numpy_s_blas_reads_the_variable_the_defaults_set():
    """The variable is the one this numpy's OpenBLAS reads: with it, no worker threads."""
    assert _threads_after_numpy(None) == 1
    assert _threads_after_numpy("2") == 2
