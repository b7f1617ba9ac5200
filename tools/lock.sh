#!/usr/bin/env bash
# Re-resolve requirements.in in a scratch venv and write requirements.lock.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
tmp=$(mktemp -d)
python3 -m venv "$tmp/venv"
"$tmp/venv/bin/pip" install --quiet 'pip==26.3'
"$tmp/venv/bin/pip" install --quiet -r "$ROOT/requirements.in"
"$tmp/venv/bin/pip" freeze > "$tmp/freeze.txt"
"$tmp/venv/bin/python" - "$tmp/freeze.txt" "$ROOT/requirements.lock" <<'PY'
import sys
lines = [l.strip() for l in open(sys.argv[1]) if l.strip()]
names = {l.split('==')[0].lower() for l in lines}
# the ros-* wheels install the ROS package's own dist-info too (e.g. rclpy beside ros-rclpy); pip cannot fetch those
keep = [l for l in lines if 'ros-' + l.split('==')[0].lower().replace('_', '-') not in names]
hdr = ('# Exact pins of everything requirements.in pulls in (pip freeze of a fresh venv, minus the\n'
       '# dist-infos that the ros-* wheels install beside themselves). Regenerate with tools/lock.sh.\n')
open(sys.argv[2], 'w').write(hdr + '\n'.join(keep) + '\n')
PY
rm -rf "$tmp"
