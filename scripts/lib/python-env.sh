# Sourced by scripts/test-all.sh and scripts/test-ecosystem.sh: one way to make a private venv
# with the mogt wheel in it.
#
# install_mogt_venv VENV WHEELS PACKAGE...
#   Creates VENV (with $PYTHON, default python3) unless it exists, pip-installs PACKAGE... and
#   maturin, builds the release abi3 wheel of python/ into WHEELS (in the Rust tests' target dir
#   and profile, so the env crates are not compiled twice) and installs it. Sets VENV to the
#   venv's absolute path.
install_mogt_venv() {
    VENV="$1"
    local wheels="$2"
    shift 2
    if [ ! -x "$VENV/bin/python" ]; then
        "${PYTHON:-python3}" -m venv "$VENV"
    fi
    VENV="$(cd "$VENV" && pwd)"
    "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
        "maturin>=1.9.4,<2" "gymnasium>=1.0,<2" "numpy>=1.23" "pytest>=7" "$@"
    rm -rf "$wheels"
    "$VENV/bin/maturin" build --release --locked -m python/Cargo.toml -i "$VENV/bin/python" -o "$wheels"
    "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check --force-reinstall \
        --no-deps "$wheels"/mogt-*.whl
}
