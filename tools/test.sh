#!/usr/bin/env bash
# Installs fwmav-swarm with what its tests need, then runs every test: C++ (ctest) and Python (pytest).
# Usage: bash tools/test.sh [extra pytest args]
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}

# C++ test framework (Debian's doctest) when it is missing
if [ ! -f /usr/include/doctest/doctest.h ]; then
  if command -v apt-get >/dev/null && [ "$(id -u)" = 0 ]; then
    echo "== installing doctest-dev (C++ test framework)"
    (apt-get install -y -qq doctest-dev >/dev/null 2>&1) || { apt-get update -qq >/dev/null && apt-get install -y -qq doctest-dev >/dev/null; }
  else
    echo "error: the C++ tests need doctest (Debian: apt-get install doctest-dev)" >&2
    exit 1
  fi
fi

# headless browser for tests/test_viz_browser.py (Debian's chromium); the test skips, naming the reason, without it
if ! command -v chromium >/dev/null && ! command -v chromium-browser >/dev/null; then
  if command -v apt-get >/dev/null && [ "$(id -u)" = 0 ]; then
    echo "== installing chromium (headless browser test of the HTML export)"
    (apt-get install -y -qq chromium >/dev/null 2>&1) || { apt-get update -qq >/dev/null && apt-get install -y -qq chromium >/dev/null 2>&1; } \
      || echo "warning: could not install chromium; tests/test_viz_browser.py will be skipped" >&2
  else
    echo "note: no chromium and no root apt-get; tests/test_viz_browser.py will be skipped" >&2
  fi
fi

echo "== installing fwmav-swarm and the test tools"
$PY -m pip install -q --disable-pip-version-check "cmeel-eigen>=3.4" "pybind11>=2.11" "scikit-build-core>=0.8" cmake ninja
$PY -m pip install -q --disable-pip-version-check torch==2.13.0   # before the train extra (CPU build)
$PY -m pip install -q --disable-pip-version-check ".[test,train]"

echo "== C++ tests (ctest)"
EIGEN_PREFIX=$($PY -c "import cmeel, os; print(cmeel.__path__[0] + '.prefix')" 2>/dev/null || true)
cmake -S . -B build/cpp-tests -G Ninja -DFWMAV_BUILD_TESTS=ON -DFWMAV_BUILD_PYTHON=OFF \
      -DCMAKE_PREFIX_PATH="$EIGEN_PREFIX" -DPython_EXECUTABLE="$(command -v $PY)" >/dev/null
cmake --build build/cpp-tests
(cd build/cpp-tests && ctest --output-on-failure)

echo "== Python tests (pytest)"
cd tests
$PY -m pytest -q "$@"
