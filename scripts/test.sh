#!/usr/bin/env bash
# The whole test suite, from a fresh clone: what the README's test command and CI run.
#
# 1. The Rust tests of every crate: plain `cargo test`, which runs the workspace's default members (every crate
#    but the Python bindings, crates/py, which only maturin builds; their tests are the pytest suite of step 3).
#    A compiler warning in any target of any crate, the bindings included, fails the suite before the tests run.
# 2. The C API from C and C++ (scripts/test-cpp.sh): the CMake package crates/capi installed into
#    target/cmake/prefix, its C-level test, and examples/cpp built with find_package and run (needs cmake, a C and
#    a C++ compiler).
# 3. The Python package: a virtual environment `.venv` at the repository root (created on the first run and
#    reused after; ignored by git), the pinned test requirements (crates/py/requirements-test.txt), then
#    `pip install .` (maturin builds the abi3 wheel in release mode into target/, so later runs rebuild only what
#    changed), then pytest (crates/py/tests, against the installed package).
#
# Needs python3 >= 3.9 with venv (set PYTHON to choose another interpreter), cargo, cmake >= 3.20, gcc/g++ (or
# another C and C++17 compiler), and PyPI and crates.io.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

PYTHON=${PYTHON:-python3}

# A compiler warning fails the suite: every target of every crate (tests, examples, benches; the Python bindings
# too, since maturin's build below is quiet) builds without one. Read from cargo's JSON messages, so that only
# rustc's diagnostics count (not cargo's own notes, such as a retried download), and cargo replays the
# diagnostics of crates built earlier, so a warm build reports them too. The diagnostics are printed as rustc
# renders them.
MESSAGES=$(mktemp)
trap 'rm -f "$MESSAGES"' EXIT
BUILD=0
cargo test --locked --no-run --all-targets --message-format=json >"$MESSAGES" || BUILD=$?
cargo check --locked -p taskspace-py --all-targets --message-format=json >>"$MESSAGES" || BUILD=$?
"$PYTHON" - "$MESSAGES" "$BUILD" <<'PY'
import json, sys

warnings = 0
for line in open(sys.argv[1]):
    try:
        message = json.loads(line)
    except ValueError:
        continue
    if message.get("reason") == "compiler-message":
        diagnostic = message["message"]
        sys.stderr.write(diagnostic.get("rendered") or diagnostic["message"] + "\n")
        warnings += diagnostic["level"] == "warning"
if sys.argv[2] != "0":
    sys.exit("scripts/test.sh: the build failed (above)")
if warnings:
    sys.exit(f"scripts/test.sh: the build has {warnings} compiler warning(s) (above); warnings fail the suite")
PY
cargo test --locked

# The C API from C and C++: CMake package, C-level test, C++ wrapper test, the C++ figure-8 loop (seconds; the
# libraries come from the cargo build above).
bash scripts/test-cpp.sh

VENV=.venv
if ! "$PYTHON" -c 'import sys; sys.exit(sys.version_info < (3, 9))' 2>/dev/null; then
  echo "scripts/test.sh: the Python tests need Python >= 3.9; '$PYTHON' is $("$PYTHON" --version 2>&1 || echo missing) (set PYTHON)" >&2
  exit 1
fi
# Reuse the venv only if its interpreter still runs (a venv breaks when the Python it came from moves).
if ! "$VENV/bin/python" -c 'import sys' 2>/dev/null; then
  echo "== creating the virtual environment $VENV with $("$PYTHON" --version 2>&1)"
  rm -rf "$VENV"
  "$PYTHON" -m venv "$VENV"
fi
PIP=("$VENV/bin/python" -m pip --disable-pip-version-check)
echo "== installing the test requirements"
"${PIP[@]}" install --quiet -r crates/py/requirements-test.txt
echo "== building and installing the taskspace package (pip install .; a cold build takes a few minutes)"
"${PIP[@]}" install --quiet .
echo "== Python tests"
"$VENV/bin/python" -m pytest
