#!/usr/bin/env bash
# Installs everything (venv, release build of pytax, the taxpolicy package) and runs the main
# job. Extra arguments go to the main job, e.g. `bash scripts/quickstart.sh --seed 3`.
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
cd "$REPO_ROOT"
setup_all
log "running the main job: taxpolicy quickstart $*"
taxpolicy quickstart "$@"
log "the venv is $VENV; activate it with: source $TAXPOLICY_CACHE/venv/bin/activate"
