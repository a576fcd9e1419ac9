#!/usr/bin/env bash
# Create .venv (if needed) and install foonkit with every extra, editable. Idempotent: a stamp
# of pyproject.toml + constraints.txt skips the install when nothing changed.
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  echo "foonkit: creating .venv with $($PYTHON --version)" >&2
  "$PYTHON" -m venv .venv
fi
stamp=.venv/.foonkit-install-stamp
want=$(cat pyproject.toml setup.py constraints.txt | sha256sum | cut -d' ' -f1)
if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
  echo "foonkit: installing dependencies into .venv (first run takes a few minutes)" >&2
  .venv/bin/python -m pip install -q --disable-pip-version-check --upgrade pip
  # PYTHONWARNINGS: the build backend's notes on editable installs are for packagers, not users
  PYTHONWARNINGS=ignore .venv/bin/python -m pip install -q --disable-pip-version-check \
    -c constraints.txt -e ".[all,dev]"
  echo "foonkit: installed; 'source .venv/bin/activate' puts foonkit on your PATH" >&2
  echo "$want" > "$stamp"
fi
