#!/usr/bin/env bash
# Set up, build and run every test of hhv-hil (the README's second command; .ci/run calls it).
# Host build into build/, firmware for Cortex-M4F into build-m4f/, then CTest over both.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
cd "$here"
tools/setup.sh
cmake --preset cortex-m4f >/dev/null
cmake --build --preset cortex-m4f
cmake --preset default >/dev/null
cmake --build --preset default
ctest --preset default "$@"
