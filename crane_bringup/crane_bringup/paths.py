"""Where crane_bringup's installed data lives, found through the ament index."""

from __future__ import annotations

import os
import sys
from collections.abc import MutableMapping
from pathlib import Path


def share_dir() -> Path:
    """``<prefix>/share/crane_bringup``, found as a ROS user expects (ament_index_python).

    Inside the project's venv nothing is sourced, so when AMENT_PREFIX_PATH is unset the
    venv's own prefix (where the set-up registered the package) is the search path.
    """
    if not os.environ.get("AMENT_PREFIX_PATH"):
        os.environ["AMENT_PREFIX_PATH"] = sys.prefix
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory("crane_bringup"))


def default_params_file() -> Path:
    return share_dir() / "params" / "crane.yaml"


def fastdds_profile_file() -> Path:
    """The Fast DDS participant profile the crane's processes start with (dds/fastdds.xml)."""
    return share_dir() / "dds" / "fastdds.xml"


#: the variables by which Fast DDS is given a profiles file (the older name first)
FASTDDS_PROFILE_VARS = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")


def use_dds_defaults(environ: MutableMapping[str, str] | None = None) -> None:
    """Set the crane's DDS defaults in ``environ`` (``os.environ``), leaving what is set.

    Discovery stays on this machine (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``), and Fast
    DDS (the default middleware) gets :func:`fastdds_profile_file`, whose longer start-up
    announcements let five processes started at once find each other in about half the
    time, unless a profiles file is set already or ``RMW_IMPLEMENTATION`` names another
    middleware. Before ``rclpy.init``: the processes a bringup starts inherit it.
    """
    env = os.environ if environ is None else environ
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    fastdds = env.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp") == "rmw_fastrtps_cpp"
    if fastdds and not any(env.get(var) for var in FASTDDS_PROFILE_VARS):
        env[FASTDDS_PROFILE_VARS[0]] = str(fastdds_profile_file())


#: what the crane's processes start with unless it is set: one OpenBLAS thread
MATH_DEFAULTS = {"OPENBLAS_NUM_THREADS": "1"}


def use_math_defaults(environ: MutableMapping[str, str] | None = None) -> None:
    """Give the processes a run starts one BLAS thread each, unless the caller chose.

    numpy's OpenBLAS starts a worker thread per core when it loads, and every process of
    the graph loads it (the ROS message modules import numpy). The crane's linear algebra
    is on 3x3 to 5x5 matrices, where threads only cost: each process spent about 0.125 s
    more CPU on start-up with them (``import crane_drive.drive_node``, ten runs side by
    side: 0.43 s against 0.31 s), on two cores shared with the lockstep ring. Read when
    OpenBLAS loads, so set before the processes start (they inherit it).
    """
    env = os.environ if environ is None else environ
    for name, value in MATH_DEFAULTS.items():
        env.setdefault(name, value)


def _installed_yaml(folder: str, what: str, name_or_path: str) -> Path:
    """A YAML file by path, or by its installed name in ``share/crane_bringup/<folder>``."""
    candidate = Path(name_or_path)
    if candidate.suffix in (".yaml", ".yml") or candidate.exists():
        if not candidate.is_file():
            raise FileNotFoundError(f"{what} file {candidate} does not exist")
        return candidate
    installed = share_dir() / folder / f"{name_or_path}.yaml"
    if not installed.is_file():
        names = sorted(p.stem for p in (share_dir() / folder).glob("*.yaml"))
        raise FileNotFoundError(f"no {what} named {name_or_path!r}; installed: {', '.join(names)}")
    return installed


def scenario_path(name_or_path: str) -> Path:
    """A scenario by installed name (``paper-000``) or by file path."""
    return _installed_yaml("scenarios", "scenario", name_or_path)


def campaign_path(name_or_path: str) -> Path:
    """A crane-sweep campaign by installed name (``shaper-rope-error``) or by file path."""
    return _installed_yaml("campaigns", "campaign", name_or_path)
