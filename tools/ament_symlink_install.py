"""Register the project's Python packages in the venv's ament index (a symlink install).

What colcon's ``--symlink-install`` does for an ament_python package, for a venv prefix:

- ``<prefix>/share/ament_index/resource_index/packages/<pkg>``: the marker that
  ``ament_index_python.get_package_share_directory`` looks for,
- ``<prefix>/share/<pkg>/package.xml``, and every data folder the package lists in
  ``[tool.crane.share]`` of its pyproject.toml, as symlinks into the source tree, so an
  edited scenario or params file is live without reinstalling,
- ``<prefix>/lib/<pkg>/<script>`` for each console script of ``[project.scripts]``, a
  symlink to ``<prefix>/bin/<script>``: where ``ros2 run <pkg> <script>`` and ``ros2 pkg
  executables`` look (ament_python installs them there).

Idempotent. Usage: ``python tools/ament_symlink_install.py PKG_DIR [PKG_DIR ...]`` with the
venv's python (the prefix is ``sys.prefix``).
"""

from __future__ import annotations

import sys
import tomllib
from pathlib import Path


def _link(target: Path, link: Path) -> None:
    link.parent.mkdir(parents=True, exist_ok=True)
    if link.is_symlink() or link.exists():
        if link.is_symlink() and link.resolve() == target.resolve():
            return
        link.unlink()
    link.symlink_to(target)


def install(pkg_dir: Path, prefix: Path) -> None:
    pkg_dir = pkg_dir.resolve()
    name = pkg_dir.name
    pyproject = tomllib.loads((pkg_dir / "pyproject.toml").read_text())
    share = prefix / "share"
    marker = share / "ament_index" / "resource_index" / "packages" / name
    marker.parent.mkdir(parents=True, exist_ok=True)
    marker.touch()
    _link(pkg_dir / "package.xml", share / name / "package.xml")
    for folder in pyproject.get("tool", {}).get("crane", {}).get("share", []):
        source = pkg_dir / folder
        if not source.is_dir():
            raise SystemExit(f"ament_symlink_install: {name}: share folder {source} is missing")
        _link(source, share / name / folder)
    for script in pyproject.get("project", {}).get("scripts", {}):
        executable = prefix / "bin" / script
        if not executable.is_file():
            raise SystemExit(f"ament_symlink_install: {name}: {executable} is not installed")
        _link(executable, prefix / "lib" / name / script)


def main(argv: list[str]) -> int:
    prefix = Path(sys.prefix)
    for arg in argv:
        install(Path(arg), prefix)
    print(f"ament_symlink_install: {len(argv)} package(s) registered under {prefix / 'share'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
