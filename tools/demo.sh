#!/usr/bin/env bash
# `make demo`: the end-to-end run on the simulated coach (tools/demo.py), after the set-up.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
# shellcheck disable=SC1091
source tools/env.sh
exec python tools/demo.py "$@"
