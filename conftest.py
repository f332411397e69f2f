"""Test-session set-up shared by every package's tests.

Each pytest run gets its own ROS domain (unless the caller set ROS_DOMAIN_ID), and DDS
discovery stays on this machine, so parallel runs and other ROS graphs never cross. Under
pytest-xdist (make test runs ``-n 2``) each worker process takes the next domain after the
run's own, so two workers never see each other's nodes either.
"""

from __future__ import annotations

import os
import random
import time
from collections.abc import Callable, Iterator

import pytest

from crane_bringup.paths import use_dds_defaults, use_math_defaults

# Domains 1..100: Fast DDS maps a domain to UDP ports 7400 + 250 * id, and ids above ~101
# collide with the Linux ephemeral port range.
DOMAINS = 100
if "ROS_DOMAIN_ID" not in os.environ:
    os.environ["ROS_DOMAIN_ID"] = str(random.SystemRandom().randint(1, DOMAINS))
# Discovery on this machine, and the DDS profile crane-bringup gives its nodes
# (crane_bringup/dds/fastdds.xml), so the tests' own nodes find a graph as fast as it forms.
use_dds_defaults()
# One BLAS thread a process, as crane-bringup gives its nodes (paths.use_math_defaults); the
# xdist workers are started after this, so they have it too.
use_math_defaults()


def _worker_domain(run_domain: int, worker: int) -> int:
    """xdist worker ``worker``'s domain: that many after the run's own (1..100 round)."""
    return (run_domain - 1 + worker) % DOMAINS + 1


# An xdist worker (gw0, gw1, ...; xdist sets the variable before conftest is imported)
# inherited the run's domain from the controller and moves on to its own. Once per process:
# the processes a test starts inherit the worker's domain as it is.
_worker = os.environ.get("PYTEST_XDIST_WORKER", "")
if _worker.startswith("gw") and os.environ.get("CRANE_TEST_WORKER_DOMAIN") != _worker:
    os.environ["ROS_DOMAIN_ID"] = str(
        _worker_domain(int(os.environ["ROS_DOMAIN_ID"]), int(_worker[2:]))
    )
    os.environ["CRANE_TEST_WORKER_DOMAIN"] = _worker


def pytest_report_header(config):
    domain = int(os.environ["ROS_DOMAIN_ID"])
    workers = getattr(config.option, "numprocesses", None)
    if workers:  # xdist's -n (an int by now, "auto" resolved)
        return (
            f"ROS_DOMAIN_ID={domain} (this run's own ROS domain); xdist worker gwN takes "
            f"{domain} + N (one domain each)"
        )
    return f"ROS_DOMAIN_ID={domain} (this run's own ROS domain)"


def pytest_collection_modifyitems(config, items):
    """Tests that share a module-scoped fixture of a test module (test_crane_sim_shaping's
    unshaped_10m) go to one xdist worker, which builds it once: ``--dist loadgroup`` (make
    test) keeps an ``xdist_group`` together and spreads everything else."""
    for item in items:
        if item.get_closest_marker("xdist_group"):
            continue  # a group of its own choosing (the process graphs) keeps it together
        info = getattr(item, "_fixtureinfo", None)
        for name in item.fixturenames if info else ():
            defs = info.name2fixturedefs.get(name)
            if defs and defs[-1].scope != "function" and defs[-1].baseid:
                item.add_marker(pytest.mark.xdist_group(f"{defs[-1].baseid}::{name}"))


# --- fixtures for tests that spin real nodes -------------------------------------------
# rclpy is imported lazily so the pure-core tests never load it.


@pytest.fixture
def ros_context() -> Iterator[object]:
    """A private rclpy Context for one test (as rclpy's own tests do), shut down after it."""
    import rclpy
    from rclpy.context import Context

    context = Context()
    rclpy.init(context=context, domain_id=int(os.environ["ROS_DOMAIN_ID"]))
    try:
        yield context
    finally:
        context.try_shutdown()


@pytest.fixture
def spin_until() -> Callable[..., bool]:
    """``spin_until(executor, predicate, timeout_s)``: spin until predicate() is true.

    Returns whether it became true; never sleeps blindly, every wait is on a condition.
    """

    def _spin_until(executor, predicate: Callable[[], bool], timeout_s: float = 10.0) -> bool:
        deadline = time.monotonic() + timeout_s
        while not predicate():
            if time.monotonic() > deadline:
                return False
            executor.spin_once(timeout_sec=0.01)
        return True

    return _spin_until


@pytest.fixture
def closing() -> Iterator[Callable[[object], object]]:
    """``closing(thing)`` returns ``thing`` and calls its ``close()`` after the test."""
    things: list[object] = []

    def _closing(thing):
        things.append(thing)
        return thing

    yield _closing
    for thing in reversed(things):
        thing.close()
