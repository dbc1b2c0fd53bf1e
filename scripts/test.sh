#!/usr/bin/env bash
# Runs every test: Rust unit/integration tests, the modelDescription golden check, the packaged
# FMUs' exported symbols, and the Python (pytest + fmpy + libcosimpy) tests on fmus/*.fmu.
source "$(dirname "$0")/env.sh"
cd "$ROOT"
echo "==> cargo test"
cargo test --workspace --release
echo "==> packaging"
cargo xtask fmu
cargo xtask check
echo "==> pytest"
"$PY" -m pytest -q tests/python
