#!/usr/bin/env bash
# The README's test command: Rust unit/integration tests (the `ci` profile: release
# optimisation without fat LTO, so the crate rebuilds in under a minute), then the Python suite.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --profile ci
python3 -m pytest
# The RLlib smoke test (marked rllib, deselected above): a local Ray with 2 env runners.
python3 -m pytest -m rllib
