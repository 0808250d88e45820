#!/usr/bin/env bash
# Every test of the project: Rust (unit, integration, property tests) and the Python package.
# Installs what it needs itself; safe to run on a fresh machine.
set -euo pipefail
cd "$(dirname "$0")/.."

echo "== Rust tests (release: the physics is unusable unoptimised)"
cargo test --workspace --release --locked
echo "== Rust tests took ${SECONDS} s"

# Python package: build the abi3 wheel with maturin into the same target dir and profile as the
# Rust tests (so the env crates are not compiled twice), install it into a private virtual
# environment and run pytest. The venv is kept between runs (.venv-ci is git-ignored).
echo "== Python package (maturin wheel + pytest)"
py_start=$SECONDS
PYTHON="${PYTHON:-python3}"
VENV="${MOGT_VENV:-.venv-ci}"
if [ ! -x "$VENV/bin/python" ]; then
    "$PYTHON" -m venv "$VENV"
fi
VENV="$(cd "$VENV" && pwd)"
# ray (no torch, ~1 min the first time): the mogt.ray tests on a local 2-node cluster; mypy: the
# package's typing test. Torch-based suites (SB3, RLlib) skip here: scripts/test-ecosystem.sh.
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
    "maturin>=1.9.4,<2" "gymnasium>=1.0,<2" "numpy>=1.23" "pytest>=7" "ray[default]>=2.9" mypy
# Non-fatal: a feature mismatch only costs build time (the wheel recompiles the env stack).
"$VENV/bin/python" python/tools/check_feature_unification.py || echo "WARNING: see python/tools/check_feature_unification.py"
WHEELS="${CARGO_TARGET_DIR:-target}/mogt-wheels"
rm -rf "$WHEELS"
"$VENV/bin/maturin" build --release --locked -m python/Cargo.toml -i "$VENV/bin/python" -o "$WHEELS"
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check --force-reinstall --no-deps "$WHEELS"/mogt-*.whl
# Run from python/tests (not the repo root) so `import mogt` finds the installed wheel, never the
# source tree.
(cd python/tests && "$VENV/bin/python" -m pytest -q -p no:cacheprovider .)
echo "== Python package took $((SECONDS - py_start)) s; whole script ${SECONDS} s"
