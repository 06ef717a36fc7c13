#!/usr/bin/env bash
# Line/region coverage the fuzz corpora reach (llvm-cov): rebuilds the targets with clang's
# source-based coverage into build-fuzz-cov/, replays each corpus once and prints the report.
# Usage: tests/fuzz/coverage.sh [CORPUS_ROOT]  (default: build-fuzz/corpus plus the committed seeds)
set -euo pipefail
here=$(cd "$(dirname "$0")/../.." && pwd)
corpus_root=${1:-$here/build-fuzz/corpus}
out=$here/build-fuzz-cov
cmake -S "$here/tests/fuzz" -B "$out" -G Ninja -DCMAKE_CXX_COMPILER=clang++ \
      -DCMAKE_CXX_FLAGS="-fprofile-instr-generate -fcoverage-mapping" >/dev/null
cmake --build "$out" >/dev/null
for t in controller_intake codec cycle_parser plant_command_link; do
  dirs=("$here/tests/fuzz/corpus/$t")
  [ -d "$corpus_root/$t" ] && dirs+=("$corpus_root/$t")
  LLVM_PROFILE_FILE="$out/$t.profraw" "$out/fuzz_$t" -runs=0 "${dirs[@]}" >/dev/null 2>&1
  llvm-profdata merge -sparse "$out/$t.profraw" -o "$out/$t.profdata"
  echo "== fuzz_$t"
  llvm-cov report "$out/fuzz_$t" -instr-profile="$out/$t.profdata" \
    -ignore-filename-regex='(/usr/|tests/fuzz/)' | sed -n '1,2p;/TOTAL/p;/control\/\|can\/\|cycle\|command_link\|model\//p'
done
