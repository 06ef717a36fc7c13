#!/usr/bin/env bash
# Set up, build and run the main job on the built-in default (the README's first command).
# Extra arguments go to `hhv run` (see `build/bin/hhv run --help`).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
cd "$here"
tools/setup.sh
cmake --preset default >/dev/null
cmake --build --preset default
exec build/bin/hhv run "$@"
