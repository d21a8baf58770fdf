#!/usr/bin/env bash
# The project's single test command (see README): the Rust workspace tests, then the Python
# module built and installed into a local virtual environment, its pytest suite (including
# the CLI-parity check) and the type-stub check.
#
#   scripts/test.sh
#
# Needs: a Rust toolchain (1.89+), Python >= 3.9 with the venv module, and access to
# crates.io and PyPI (first run only; later runs reuse .venv and the cargo target directory).
#
# Environment:
#   CARGO_TARGET_DIR  cargo's target directory (default: target/ at the repository root);
#                     reused by the Python build, so nothing is compiled twice.
#   PYTHON            the interpreter that creates .venv (default: python3).
#   SKIP_CARGO_TESTS  set to 1 to skip `cargo test --workspace` (e.g. when iterating on Python).
#   PY_BUILD_PROFILE  cargo profile of the Python extension: release (default) or dev. On this
#                     2-core machine a warm run takes ~50 s with release and ~2 min with dev
#                     (pytest 22 s vs 74 s); dev avoids compiling the dependencies a second
#                     time, in release, on a cold target directory.
#   SPH_SWARM_CLI     an sph-swarm binary to compare the Python results with (default: the
#                     debug build of this checkout, built here).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
target="${CARGO_TARGET_DIR:-$root/target}"
export CARGO_TARGET_DIR="$target"
python="${PYTHON:-python3}"
venv="$root/.venv"

step() { printf '\n==> %s\n' "$*"; }

if [[ "${SKIP_CARGO_TESTS:-0}" != 1 ]]; then
    step "cargo test --workspace"
    cargo test --workspace
fi

if [[ -n "${SPH_SWARM_CLI:-}" ]]; then
    cli="$SPH_SWARM_CLI"
else
    step "building the command line (for the Python/CLI parity test)"
    cargo build --bin sph-swarm
    cli="$target/debug/sph-swarm"
fi

step "Python virtual environment ($venv)"
if [[ ! -x "$venv/bin/python" ]]; then
    "$python" -m venv "$venv"
fi
vpy="$venv/bin/python"
"$vpy" -m pip install --quiet --disable-pip-version-check -r crates/sph-py/requirements-test.txt

profile="${PY_BUILD_PROFILE:-release}"
step "pip install ./crates/sph-py[plot] (maturin, $profile build)"
# --no-build-isolation: build with the pinned maturin just installed instead of fetching one.
# PYO3_PYTHON: the pyo3 build scripts configure for the venv's interpreter.
# MATURIN_PEP517_ARGS: maturin's cargo profile (pip builds release by default).
PYO3_PYTHON="$vpy" MATURIN_PEP517_ARGS="--profile $profile" "$vpy" -m pip install --quiet \
    --disable-pip-version-check --no-build-isolation --no-deps --force-reinstall "./crates/sph-py[plot]"

step "stubtest"
# From an empty directory, so that only the installed package (not crates/sph-py/python, nor
# a second copy found under the working directory) is seen.
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
(cd "$scratch" && "$vpy" -m mypy.stubtest sph_swarm._sph_swarm && "$vpy" -m mypy.stubtest sph_swarm)

step "pytest"
# Last, so the log ends on pytest's summary line.
# Run from the crate directory (its pyproject.toml holds the pytest configuration) against the
# installed package. Exit status 5 (no tests collected) fails like any other non-zero status.
status=0
(cd crates/sph-py && SPH_SWARM_CLI="$cli" "$vpy" -m pytest -q -p no:cacheprovider) || status=$?
if [[ $status -ne 0 ]]; then
    [[ $status -eq 5 ]] && echo "pytest collected no tests" >&2
    exit "$status"
fi

