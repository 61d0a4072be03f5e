#!/usr/bin/env bash
# The test command: the default (not slow) test suite, headless.
set -euo pipefail
cd "$(dirname "$0")/.."
. .venv/bin/activate
export SDL_VIDEODRIVER=dummy SDL_AUDIODRIVER=dummy MUJOCO_GL=egl PYGAME_HIDE_SUPPORT_PROMPT=1
exec python -m pytest -q "$@"
