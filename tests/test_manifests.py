"""Each package's package.xml declares what its modules import, and nothing they do not."""

from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = [
    "crane_common",
    "crane_sim",
    "crane_shaper",
    "crane_trajectory",
    "crane_drive",
    "crane_bringup",
]
# rosdep keys of the Python libraries we import
ROSDEP = {
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "yaml": "python3-yaml",
    "matplotlib": "python3-matplotlib",
    "pandas": "python3-pandas",
    "dask": "python3-dask",
    "distributed": "python3-distributed",
    "tqdm": "python3-tqdm",
    "foxglove": "python3-foxglove-sdk-pip",
}
# none exempt: a package declares exactly the packages its modules import
VIA_INTERFACES: set[str] = set()


def _imports(package: str) -> set[str]:
    names = set()
    for path in (ROOT / package / package).glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split(".")[0])
    return {n for n in names if n not in sys.stdlib_module_names and n != package}


def _declared(package: str) -> set[str]:
    root = ET.parse(ROOT / package / "package.xml").getroot()
    return {e.text for e in root if e.tag in ("depend", "exec_depend") and e.text}


@pytest.mark.parametrize("package", PACKAGES)
def test_package_xml_matches_the_imports(package):
    needed = {ROSDEP.get(n, n) for n in _imports(package)}
    declared = _declared(package)
    assert needed - declared == set(), f"{package}: imported but not declared"
    unused = declared - needed - VIA_INTERFACES
    assert unused == set(), f"{package}: declared but never imported"


@pytest.mark.parametrize("package", PACKAGES)
def test_console_scripts_are_where_ros2_run_looks(package):
    """``ros2 run PKG EXE`` and ``ros2 pkg executables`` look in <prefix>/lib/PKG."""
    import configparser
    import os

    from ament_index_python.packages import get_package_prefix

    os.environ.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    cfg = configparser.ConfigParser()
    cfg.read(ROOT / package / "setup.cfg")
    entries = cfg.get("options.entry_points", "console_scripts", fallback="")
    scripts = [line.split("=")[0].strip() for line in entries.splitlines() if line.strip()]
    lib = Path(get_package_prefix(package)) / "lib" / package
    for script in scripts:
        assert os.access(lib / script, os.X_OK), f"{lib / script} is not an executable"
    if not scripts:
        return
    # the ament_python convention that puts them there under colcon
    assert cfg.get("install", "install_scripts", fallback="") == f"$base/lib/{package}"
    assert cfg.get("develop", "script_dir", fallback="") == f"$base/lib/{package}"


def test_a_choice_parameter_names_its_choices_as_a_constraint():
    """``ros2 param describe`` prints additional_constraints under "Constraints:"."""
    from crane_common.params import ParamSpec
    from crane_common.ros import descriptor

    choice = descriptor(ParamSpec("shaper.kind", "zv", "the shaper", choices=("zv", "zvd")))
    assert choice.additional_constraints == "one of: zv, zvd"
    assert descriptor(ParamSpec("x", 1.0, "a number", "m", 0.0, 2.0)).additional_constraints == ""


@pytest.mark.parametrize("package", PACKAGES)
def test_the_venv_holds_every_data_file_of_setup_cfg_as_a_live_link(package):
    """make setup installs setup.cfg's data files as colcon --symlink-install does."""
    sys.path.insert(0, str(ROOT / "tools"))
    try:
        from ament_symlink_install import data_files
    finally:
        sys.path.pop(0)
    pairs = data_files(ROOT / package)
    dests = {dest for dest, _ in pairs}
    assert f"share/ament_index/resource_index/packages/{package}" in dests
    assert f"share/{package}/package.xml" in dests
    for dest, source in pairs:
        installed = Path(sys.prefix) / dest
        assert installed.is_symlink(), f"{installed} is not a link"
        assert installed.resolve() == source.resolve()
    if package == "crane_bringup":
        scenarios = Path(sys.prefix) / "share" / package / "scenarios"
        assert (scenarios / "koper-demo.yaml").is_file()
