#!/usr/bin/env bash
# The torch-based suites: Stable-Baselines3 and RLlib on mogt (python/tests/test_sb3.py,
# test_rllib.py and the docs pages' examples). Not part of scripts/test-all.sh: torch from the
# package index brings 3-5 GB of CUDA libraries (a venv with torch, SB3 and ray[rllib] is about
# 6 GB; about 5 minutes to install). Installs what it needs itself into its own venv
# (.venv-eco, git-ignored, kept between runs).
set -euo pipefail
cd "$(dirname "$0")/.."

# shellcheck source=lib/python-env.sh
. scripts/lib/python-env.sh
install_mogt_venv "${MOGT_ECO_VENV:-.venv-eco}" "${CARGO_TARGET_DIR:-target}/mogt-wheels-eco" \
    torch "stable-baselines3>=2.4" "ray[rllib]>=2.40"
# From python/tests so the installed wheel is imported, not the source tree.
(cd python/tests && "$VENV/bin/python" -m pytest -q -p no:cacheprovider -rs \
    test_sb3.py test_rllib.py test_docs_examples.py)
echo "== ecosystem suites took ${SECONDS} s"
