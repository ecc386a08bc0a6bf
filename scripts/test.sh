#!/usr/bin/env bash
# The README's test command: Rust unit/integration tests (the `ci` profile: release
# optimisation without fat LTO, so the crate rebuilds in under a minute), then the Python suite.
# The RLlib smoke test (marked rllib, deselected from the main run) starts a local Ray with
# 2 env runners, mostly waiting on Ray's start-up: it runs beside the Rust tests, which need
# no timing, and its exit status is checked before the Python suite.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --profile ci --tests --quiet
python3 -m pytest -m rllib &
rllib=$!
cargo test --profile ci
wait "$rllib"
python3 -m pytest
