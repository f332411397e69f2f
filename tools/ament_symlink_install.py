"""Register the project's Python packages in the venv's ament index (a symlink install).

What ``colcon build --symlink-install`` does for an ament_python package, for the venv
prefix that ``make setup`` installs into with ``pip install -e`` (pip's editable wheels
carry no data files and put console scripts in ``bin``). Read from the package's
``setup.cfg``, the same metadata pip and colcon use:

- ``[options.data_files]``: each ``DEST = PATTERN`` installed as symlinks into the source
  tree (the ament index marker, ``share/<pkg>/package.xml``, the data folders), so an
  edited scenario or params file is live without reinstalling; a ``folder/*`` pattern
  links the folder itself, so a new file in it is live too;
- ``[options.entry_points] console_scripts``: ``<prefix>/lib/<pkg>/<script>``, a symlink
  to ``<prefix>/bin/<script>``, where ``ros2 run <pkg> <script>`` and ``ros2 pkg
  executables`` look (ament_python installs them there).

Idempotent. Usage: ``python tools/ament_symlink_install.py PKG_DIR [PKG_DIR ...]`` with the
venv's python (the prefix is ``sys.prefix``).
"""

from __future__ import annotations

import configparser
import shutil
import sys
from pathlib import Path


def _link(target: Path, link: Path) -> None:
    link.parent.mkdir(parents=True, exist_ok=True)
    if link.is_symlink() or link.exists():
        if link.is_symlink() and link.resolve() == target.resolve():
            return
        if link.is_dir() and not link.is_symlink():
            shutil.rmtree(link)  # a copy left by an earlier, non-symlink install
        else:
            link.unlink()
    link.symlink_to(target)


def _lines(value: str) -> list[str]:
    return [line.strip() for line in value.splitlines() if line.strip()]


def data_files(pkg_dir: Path) -> list[tuple[str, Path]]:
    """``(destination relative to the prefix, source)`` pairs of setup.cfg's data files."""
    cfg = configparser.ConfigParser()
    cfg.read(pkg_dir / "setup.cfg")
    pairs: list[tuple[str, Path]] = []
    if not cfg.has_section("options.data_files"):
        return pairs
    for dest, patterns in cfg.items("options.data_files"):
        for pattern in _lines(patterns):
            folder = Path(pattern).parent
            if pattern.endswith("/*") and Path(dest).name == folder.name:
                pairs.append((dest, pkg_dir / folder))
                continue
            sources = sorted(pkg_dir.glob(pattern))
            if not sources:
                raise SystemExit(
                    f"ament_symlink_install: {pkg_dir.name}: {pattern} matches nothing"
                )
            pairs += [(f"{dest}/{source.name}", source) for source in sources]
    return pairs


def console_scripts(pkg_dir: Path) -> list[str]:
    cfg = configparser.ConfigParser()
    cfg.read(pkg_dir / "setup.cfg")
    entries = cfg.get("options.entry_points", "console_scripts", fallback="")
    return [line.split("=", 1)[0].strip() for line in _lines(entries)]


def install(pkg_dir: Path, prefix: Path) -> None:
    pkg_dir = pkg_dir.resolve()
    name = pkg_dir.name
    for dest, source in data_files(pkg_dir):
        _link(source, prefix / dest)
    for script in console_scripts(pkg_dir):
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
