#!/usr/bin/env bash
# `make test`: colcon test over every package, then the cross-package system tests in tests/,
# then one closing line "N passed, N failed, N skipped" over all of them. Non-zero exit on any failure.
set -uo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$ROOT"
# shellcheck disable=SC1091
source tools/env.sh
# Headless Chromium renders the report and the operator page in the tests (Debian's package,
# installed once when missing; the tests fail, never skip, without it).
if ! command -v chromium >/dev/null; then
  if [ "$(id -u)" -eq 0 ] && command -v apt-get >/dev/null; then
    DEBIAN_FRONTEND=noninteractive apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null \
      || echo "make test: apt-get install chromium failed; the rendering tests will fail" >&2
  else
    echo "make test: chromium is missing (apt-get install chromium, needs root); the rendering tests will fail" >&2
  fi
fi
rm -rf build/*/pytest.xml build/system_tests
colcon test --event-handlers console_direct+ --parallel-workers 2 --return-code-on-test-failure
colcon_rc=$?
mkdir -p build/system_tests
python -m pytest tests -v -p no:cacheprovider --junitxml=build/system_tests/pytest.xml
pytest_rc=$?
colcon test-result --all --verbose > build/test-result.txt 2>&1
python tools/test_summary.py build
summary_rc=$?
if [ $colcon_rc -ne 0 ] || { [ $pytest_rc -ne 0 ] && [ $pytest_rc -ne 5 ]; } || [ $summary_rc -ne 0 ]; then
  exit 1
fi
