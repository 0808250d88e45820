#!/usr/bin/env bash
# The torch-based suites: Stable-Baselines3 and RLlib on mogt (python/tests/test_sb3.py,
# test_rllib.py and the docs pages' examples). Not part of scripts/test-all.sh: torch from the
# package index brings 3-5 GB of CUDA libraries (a venv with torch, SB3 and ray[rllib] is about
# 6 GB; about 5 minutes to install). Installs what it needs itself into its own venv
# (.venv-eco, git-ignored, kept between runs).
set -euo pipefail
cd "$(dirname "$0")/.."

PYTHON="${PYTHON:-python3}"
VENV="${MOGT_ECO_VENV:-.venv-eco}"
if [ ! -x "$VENV/bin/python" ]; then
    "$PYTHON" -m venv "$VENV"
fi
VENV="$(cd "$VENV" && pwd)"
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
    "maturin>=1.9.4,<2" "gymnasium>=1.0,<2" "numpy>=1.23" "pytest>=7" \
    torch "stable-baselines3>=2.4" "ray[rllib]>=2.40"
WHEELS="${CARGO_TARGET_DIR:-target}/mogt-wheels-eco"
rm -rf "$WHEELS"
"$VENV/bin/maturin" build --release --locked -m python/Cargo.toml -i "$VENV/bin/python" -o "$WHEELS"
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check --force-reinstall --no-deps "$WHEELS"/mogt-*.whl
# From python/tests so the installed wheel is imported, not the source tree.
(cd python/tests && "$VENV/bin/python" -m pytest -q -p no:cacheprovider -rs \
    test_sb3.py test_rllib.py test_docs_examples.py)
echo "== ecosystem suites took ${SECONDS} s"
