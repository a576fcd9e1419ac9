#!/usr/bin/env bash
# The main job, end to end on the bundled example. Installs what it needs first.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install.sh
exec .venv/bin/foonkit demo --overwrite "$@"
