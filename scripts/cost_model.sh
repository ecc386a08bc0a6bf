#!/usr/bin/env bash
# Per-stage cost model of one closed-loop step: builds the driver
# rust/examples/cost_model.rs with the `profiling` profile (release = fat LTO, plus debug
# info, which callgrind's inline attribution needs; Cargo.toml already defines it) and runs
# benchmarks/cost_model.py: callgrind on a steady trot (plane, rough), the crawl (plane) and
# on standing, the analytic ABA flop count, native stage timings and the bounds, and the
# closed loop's share (bare step / walk_step, bare step / env step). Writes
# docs/results/cost_model/ (cost_model.md, summary.json). Single-threaded; about 30 s of one core after the build.
# Needs valgrind, binutils (addr2line, objdump) and python3.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --profile profiling --example cost_model
python3 benchmarks/cost_model.py --binary target/profiling/examples/cost_model "$@"
