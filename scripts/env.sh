# Shared set-up for scripts/quickstart.sh and scripts/test.sh; source it, don't run it.
#
# The Python venv (torch is large) and the cargo target directory live outside the clone in
# $TAXPOLICY_CACHE (default ~/.cache/taxpolicy), so a fresh clone reuses them. The venv is keyed
# on the hash of requirements/dev.txt: change the file and a new venv is built once.
set -euo pipefail

REPO_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export TAXPOLICY_CACHE="${TAXPOLICY_CACHE:-$HOME/.cache/taxpolicy}"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$TAXPOLICY_CACHE/target}"
# maturin must never try to download a Rust toolchain.
export MATURIN_NO_INSTALL_RUST=1
mkdir -p "$TAXPOLICY_CACHE"

# The time stamp lets a log show how long each set-up stage took.
log() { printf '\033[1m[taxpolicy %s]\033[0m %s\n' "$(date +%H:%M:%S)" "$*" >&2; }

ensure_venv() {
  local req="$REPO_ROOT/requirements/dev.txt"
  local key
  key="$(cat "$req" | sha256sum | cut -c1-12)-py$(python3 -c 'import sys; print("%d%d" % sys.version_info[:2])')"
  export VENV="$TAXPOLICY_CACHE/venv-$key"
  if [ ! -f "$VENV/.complete" ]; then
    log "creating venv $VENV (first run downloads torch; later runs reuse it)"
    rm -rf "$VENV"
    python3 -m venv "$VENV"
    "$VENV/bin/pip" install --quiet --upgrade pip
    "$VENV/bin/pip" install --quiet -r "$req"
    touch "$VENV/.complete"
  fi
  ln -sfn "$VENV" "$TAXPOLICY_CACHE/venv"
  export PATH="$VENV/bin:$PATH"
  export PYO3_PYTHON="$VENV/bin/python"
}

# The wheel also carries the `taxsim` command (a console script of pytax), so this is the only
# Rust build of the set-up.
build_pytax() {
  log "building pytax and the taxsim command (release; cached in $CARGO_TARGET_DIR)"
  local out="$TAXPOLICY_CACHE/wheels"
  rm -rf "$out"
  (cd "$REPO_ROOT" && maturin build --release --locked --quiet --interpreter "$VENV/bin/python" --out "$out" >&2)
  pip install --quiet --no-deps --force-reinstall "$out"/pytax-*.whl
}

install_training() {
  pip install --quiet --no-deps --force-reinstall "$REPO_ROOT/training"
  # setuptools leaves its build tree in the source folder.
  rm -rf "$REPO_ROOT/training/build"
}

setup_all() {
  ensure_venv
  build_pytax
  install_training
}
