#!/usr/bin/env bash
# Build the repo as a ROS 2 workspace the way a ROS user does, against the venv's ROS, and
# run the offline job from the install space:
#   WS/src/crane (the tracked files) -> colcon build --symlink-install -> source
#   WS/install/setup.bash -> the packages, the scenarios and crane-offline come from WS.
#   usage: tools/colcon_check.sh VENV_DIR WORKSPACE_DIR
set -euo pipefail
venv=$(cd "$1" && pwd)
ws=$2
repo=$(cd "$(dirname "$0")/.." && pwd)
rm -rf "$ws" && mkdir -p "$ws/src/crane"
ws=$(cd "$ws" && pwd)
# the tracked (and new, unignored) files only: no venv, no build tree in the workspace
(cd "$repo" && git ls-files -co --exclude-standard -z | tar -c --null -T - -f -) |
  tar -x -C "$ws/src/crane"
export PATH="$venv/bin:$PATH"
# the ROS underlay: the venv's wheels (they ship no setup.bash to source)
export AMENT_PREFIX_PATH="$venv" CMAKE_PREFIX_PATH="$venv"
cd "$ws"
log="$ws/colcon-build.log"
if ! colcon build --symlink-install >"$log" 2>&1; then
  cat "$log" >&2
  echo "colcon_check: colcon build failed (log: $log)" >&2
  exit 1
fi
set +u  # colcon's setup files read unset variables
# shellcheck disable=SC1091
source install/setup.bash
set -u
python3 - "$ws" <<'PY'
import sys
from pathlib import Path

from ament_index_python.packages import get_package_prefix, get_package_share_directory

import crane_bringup
import crane_interfaces.msg

ws = Path(sys.argv[1])
for what, where in [
    ("crane_bringup", crane_bringup.__file__),
    ("crane_interfaces", crane_interfaces.msg.__file__),
    ("share/crane_bringup", get_package_share_directory("crane_bringup")),
    ("prefix of crane_sim", get_package_prefix("crane_sim")),
]:
    if ws not in Path(where).resolve().parents and ws not in Path(where).parents:
        sys.exit(f"colcon_check: {what} comes from {where}, not from the workspace {ws}")
    print(f"colcon_check: {what}: {where}")
PY
exe="install/crane_bringup/lib/crane_bringup/crane-offline"  # where `ros2 run` looks
test -x install/crane_sim/lib/crane_sim/plant_node
"$exe" paper-000 --no-compare >"$ws/offline.txt"
grep -q "whole run" "$ws/offline.txt" || { cat "$ws/offline.txt" >&2; exit 1; }
echo "colcon_check: colcon build and crane-offline paper-000 from $ws/install: ok"
