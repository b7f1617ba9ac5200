#!/usr/bin/env bash
# Idempotent set-up of the embedded default (no ROS on the machine):
#   1. .venv with every dependency pinned by requirements.lock (ROS 2 Jazzy wheels included),
#   2. repair of the wheels' builder paths inside .venv/share (docs/ros2-from-pypi.md),
#   3. colcon build of src/ into install/,
#   4. the numba kernels (position filter, crest rules, impact onset, window span) compiled into their cache (seconds, once, in one process).
# Each step runs only when its input changed since the last run.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
VENV="$ROOT/.venv"
PY=${PYTHON:-python3}
cd "$ROOT"

say() { printf '[setup] %s\n' "$*"; }

if [ ! -x "$VENV/bin/python" ]; then
  say "creating $VENV with $($PY --version 2>&1)"
  "$PY" -m venv "$VENV"
fi

lock_sha=$(sha256sum requirements.lock | cut -d' ' -f1)
if [ "$(cat "$VENV/.lock-sha256" 2>/dev/null)" != "$lock_sha" ]; then
  say "installing pinned dependencies (requirements.lock)"
  "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check --upgrade 'pip==26.3'
  "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check -r requirements.lock
  "$VENV/bin/python" tools/fix_ros_wheels.py "$VENV"
  echo "$lock_sha" > "$VENV/.lock-sha256"
else
  say "dependencies up to date"
fi

src_sha=$( (find src colcon.meta -type f -not -path '*/__pycache__/*' -not -name '*.pyc' -print0 \
  | sort -z | xargs -0 sha256sum; echo "$lock_sha") | sha256sum | cut -d' ' -f1)
if [ -f install/setup.bash ] && [ "$(cat install/.src-sha256 2>/dev/null)" = "$src_sha" ]; then
  say "workspace build up to date"
else
  say "colcon build"
  exec 9>"$ROOT/.setup.lock"; flock 9   # one build at a time in this workspace
  export PATH="$VENV/bin:$PATH" CMAKE_PREFIX_PATH="$VENV" AMENT_PREFIX_PATH="$VENV"
  # --symlink-install leaves links to files that were moved or deleted since; setuptools refuses them
  [ -d build ] && find build install -xtype l -delete 2>/dev/null || true
  "$VENV/bin/colcon" build --symlink-install --metas colcon.meta --event-handlers console_cohesion- summary+ status- \
    --cmake-args -DPython3_EXECUTABLE="$VENV/bin/python" -DBUILD_TESTING=OFF
  echo "$src_sha" > install/.src-sha256
fi

# the compiled steps (filter, trigger, GPS updates, crest rules, window span): one process imports
# every kernel module (each loads its cache when it is current, else compiles now) and runs the
# filters' warm-ups, so no node or test pays a first compilation
PYTHONPATH="$ROOT/src/crossing_detector:$ROOT/src/aba_acquisition${PYTHONPATH:+:$PYTHONPATH}" "$VENV/bin/python" -c \
  'from crossing_detector import assess, window, tacho_kernel, trigger_kernel, fusion_kernel, fusion_update_kernel
fusion_kernel.warm_up()
fusion_update_kernel.warm_up()'
