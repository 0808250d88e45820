#!/usr/bin/env bash
# Every test of the project: Rust (unit, integration, property tests) and the Python package.
# Installs what it needs itself; safe to run on a fresh machine.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== Rust tests (release: the physics is unusable unoptimised)"
cargo test --workspace --release --locked
echo "== Rust tests took ${SECONDS} s"

# Python package: the abi3 wheel built with maturin, installed into a private virtual
# environment (kept between runs; .venv-ci is git-ignored), then pytest.
echo "== Python package (maturin wheel + pytest)"
py_start=$SECONDS
# shellcheck source=lib/python-env.sh
. scripts/lib/python-env.sh
# ray (no torch, ~1 min the first time): the mogt.ray tests on a local 2-node cluster; mypy: the
# package's typing test. Torch-based suites (SB3, RLlib) skip here: scripts/test-ecosystem.sh.
install_mogt_venv "${MOGT_VENV:-.venv-ci}" "${CARGO_TARGET_DIR:-target}/mogt-wheels" \
    "ray[default]>=2.9" mypy
# Non-fatal: a feature mismatch only costs build time (the wheel recompiles the env stack).
"$VENV/bin/python" python/tools/check_feature_unification.py || echo "WARNING: see python/tools/check_feature_unification.py"
# Run from python/tests (not the repo root) so `import mogt` finds the installed wheel, never the
# source tree.
(cd python/tests && "$VENV/bin/python" -m pytest -q -p no:cacheprovider .)
echo "== Python package took $((SECONDS - py_start)) s; whole script ${SECONDS} s"
