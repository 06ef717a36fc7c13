#!/usr/bin/env bash
# Self-check of a set-up (tools/setup.sh --check; tools/test.sh runs it first): compiles and
# links a tiny program with each toolchain the build uses and imports every Python module.
#
# Each failure is one line naming what failed and the package that provides it; exit 1 if any
# failed, 0 with one "setup check: ok" line otherwise. Installs nothing, writes only to a
# temporary directory that it removes. Takes ~3 s.
set -uo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failed=0

fail() {  # fail WHAT PACKAGE
  echo "setup check: $1: install Debian package '$2' (tools/setup.sh names it; run it)" >&2
  failed=1
}

# Programs the build, the tests and the tools call, and their Debian packages.
programs=(
  "cmake cmake" "ninja ninja-build" "git git" "pkg-config pkg-config"
  "arm-none-eabi-g++ gcc-arm-none-eabi" "arm-none-eabi-size binutils-arm-none-eabi"
  "qemu-system-arm qemu-system-arm" "qemu-system-x86_64 qemu-system-x86"
  "busybox busybox-static" "cpio cpio" "insmod kmod" "candump can-utils" "cansend can-utils"
  "ip iproute2" "clang++ clang" "valgrind valgrind" "octave-cli octave"
  "debootstrap debootstrap" "cyclictest rt-tests" "python3 python3"
)
for entry in "${programs[@]}"; do
  read -r program package <<<"$entry"
  command -v "$program" >/dev/null 2>&1 || fail "no '$program' on PATH" "$package"
done
[ -x /bin/busybox ] || fail "no /bin/busybox (the vcan VM's init)" busybox-static

# The ECU toolchain with the Cortex-M4F flags of cmake/toolchains/arm-none-eabi-cortex-m4f.cmake:
# the C++ standard headers come from libstdc++-arm-none-eabi-newlib, libc/libm from newlib.
cat > "$work/m4f.cpp" <<'EOF'
#include <cmath>
#include <cstdint>
#include <cstring>
std::uint32_t probe(float x, char* out) {
  std::memset(out, 0, 4);
  return static_cast<std::uint32_t>(std::sqrt(x));
}
int main() { char b[4]; return static_cast<int>(probe(4.0f, b)); }
EOF
if command -v arm-none-eabi-g++ >/dev/null 2>&1; then
  m4f=(-mthumb -mcpu=cortex-m4 -mfloat-abi=hard -mfpu=fpv4-sp-d16 -std=c++17 -fno-exceptions
       -fno-rtti)
  if ! arm-none-eabi-g++ "${m4f[@]}" -c "$work/m4f.cpp" -o "$work/m4f.o" 2>"$work/m4f.err"; then
    if grep -qE "cstdint|cstring|cmath" "$work/m4f.err"; then
      fail "arm-none-eabi-g++ finds no C++ standard headers" libstdc++-arm-none-eabi-newlib
    else
      fail "arm-none-eabi-g++ cannot compile for Cortex-M4F ($(head -n1 "$work/m4f.err"))" \
        gcc-arm-none-eabi
    fi
  elif ! arm-none-eabi-g++ "${m4f[@]}" --specs=nosys.specs "$work/m4f.o" -o "$work/m4f.elf" \
      2>"$work/m4f.err"; then
    fail "arm-none-eabi-g++ cannot link against newlib ($(head -n1 "$work/m4f.err"))" \
      libnewlib-arm-none-eabi
  fi
fi

# The host compiler in C++20 with each library header the host build and tests include.
host_libs=(
  "Eigen/Dense libeigen3-dev -I/usr/include/eigen3"
  "CLI/CLI.hpp libcli11-dev"
  "nlohmann/json.hpp nlohmann-json3-dev"
  "gtest/gtest.h libgtest-dev"
  "gmock/gmock.h libgmock-dev"
  "benchmark/benchmark.h libbenchmark-dev"
)
if command -v g++ >/dev/null 2>&1; then
  printf '#include <span>\nint main() { int a[2]{}; return static_cast<int>(std::span(a).size()) - 2; }\n' \
    > "$work/host.cpp"
  g++ -std=c++20 "$work/host.cpp" -o "$work/host" 2>/dev/null && "$work/host" ||
    fail "g++ cannot build and run a C++20 program" build-essential
  # All headers in one compile; one compile each only to name what is missing.
  : > "$work/libs.cpp"
  for entry in "${host_libs[@]}"; do
    read -r header _ <<<"$entry"
    printf '#include <%s>\n' "$header" >> "$work/libs.cpp"
  done
  if ! g++ -std=c++20 -I/usr/include/eigen3 -fsyntax-only "$work/libs.cpp" 2>/dev/null; then
    for entry in "${host_libs[@]}"; do
      read -r header package flag <<<"$entry"
      printf '#include <%s>\nint main() {}\n' "$header" > "$work/lib.cpp"
      g++ -std=c++20 ${flag:-} -fsyntax-only "$work/lib.cpp" 2>/dev/null ||
        fail "g++ finds no <$header>" "$package"
    done
  fi
else
  fail "no g++ on PATH" build-essential
fi

# clang with libFuzzer and AddressSanitizer (tests/fuzz): the runtimes are libclang-rt-14-dev.
if command -v clang++ >/dev/null 2>&1; then
  printf '#include <cstddef>\n#include <cstdint>\nextern "C" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }\n' \
    > "$work/fuzz.cpp"
  clang++ -fsanitize=fuzzer,address "$work/fuzz.cpp" -o "$work/fuzz" 2>/dev/null ||
    fail "clang++ cannot link -fsanitize=fuzzer,address" libclang-rt-14-dev
fi

# Every Python module the tests and tools import, from the project's virtualenv.
python="$here/.venv/bin/python"
if [ ! -x "$python" ]; then
  echo "setup check: no .venv/bin/python: run tools/setup.sh (it makes .venv from tools/requirements.txt)" >&2
  failed=1
else
  for entry in "can python-can" "cantools cantools" "canmatrix.formats canmatrix" \
               "numpy numpy" "matplotlib.pyplot matplotlib" "pytest pytest" "hhv_trace tools/" \
               "distributed distributed" "pyarrow.parquet pyarrow" "tqdm tqdm" "hhv_campaign tools/" \
               "pyxcp pyxcp" "pya2l pya2ldb" "serial pyserial" "udsoncan udsoncan" \
               "isotp can-isotp"; do
    read -r module package <<<"$entry"
    MPLBACKEND=Agg "$python" -c "import $module" 2>/dev/null || {
      echo "setup check: .venv cannot import '$module': pip package '$package' (tools/requirements.txt; run tools/setup.sh)" >&2
      failed=1
    }
  done
fi

if [ "$failed" = 0 ]; then
  echo "setup check: ok (arm-none-eabi C++17 for Cortex-M4F, host C++20, clang libFuzzer+ASan, Python modules)"
fi
exit "$failed"
