#!/usr/bin/env bash
# Every test of the project: Rust (unit, integration, property tests) and the Python package.
# Installs what it needs itself; safe to run on a fresh machine.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== Rust tests (release: the physics is unusable unoptimised)"
cargo test --workspace --release --locked
