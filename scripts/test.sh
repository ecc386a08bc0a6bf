#!/usr/bin/env bash
# The README's test command: Rust unit/integration tests, then the Python suite.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --release
python3 -m pytest
