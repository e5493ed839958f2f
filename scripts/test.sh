#!/usr/bin/env bash
# The whole test suite: formatting and lints, `cargo test --workspace` in release, ruff and
# pytest against freshly built bindings. Exits non-zero on the first failure.
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
cd "$REPO_ROOT"
setup_all

log "cargo fmt --check"
cargo fmt --all -- --check
log "cargo clippy"
cargo clippy --workspace --release --all-targets --locked -- -D warnings
log "cargo test --workspace (release)"
cargo test --workspace --release --locked
log "ruff"
ruff check .
log "pytest"
pytest -q
