#!/usr/bin/env bash
# Builds the libFuzzer targets into build-fuzz/ with clang++ and runs each for a fixed time
# (HHV_FUZZ_SECONDS, default 20); tools/test.sh calls it. Extra arguments go to ctest.
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
seconds=${HHV_FUZZ_SECONDS:-20}
cmake -S "$here/tests/fuzz" -B "$here/build-fuzz" -G Ninja -DCMAKE_CXX_COMPILER=clang++ \
      -DHHV_FUZZ_SECONDS="$seconds" >/dev/null
cmake --build "$here/build-fuzz"
ctest --test-dir "$here/build-fuzz" --output-on-failure "$@"
