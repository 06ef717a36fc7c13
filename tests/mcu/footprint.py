#!/usr/bin/env python3
# Footprint of the Cortex-M4F image: section sizes (arm-none-eabi-size -A) and flash code by
# component (arm-none-eabi-nm), as the table in docs/mcu.md is made.
"""Usage: footprint.py [IMAGE]   (default build-m4f/bin/hhv_vector_runner.elf)"""
import pathlib
import re
import shutil
import subprocess
import sys

SECTIONS = (".vectors", ".text", ".ARM.exidx", ".init_array", ".stack", ".data", ".bss")

# (component, test on the demangled symbol name); the first match wins.
COMPONENTS = (
    ("hhv::control::generated (map mode's tables)", lambda n: "hhv::control::generated::" in n),
    ("hhv::control (controller)", lambda n: "hhv::control::" in n or "ControllerWorkload" in n),
    ("hhv::model (float)", lambda n: "hhv::model::" in n),
    ("hhv::can (codec, E2E)", lambda n: "hhv::can::" in n),
    ("vector runner (hhv::mcu, main)", lambda n: "hhv::mcu" in n or n == "main"
     or "anonymous namespace" in n or n.startswith("_GLOBAL__sub_I")),
    ("startup + semihosting (port)", lambda n: n.startswith("hhv_")),
    ("libgcc: soft double (runner's parser), float<->int64",
     lambda n: re.search(r"df[23]|sf[23]|__aeabi_|__float|__fix|__udivmoddi", n) is not None),
    ("newlib: float libm, string", lambda n: True),
)


def main(argv):
    image = pathlib.Path(argv[1] if len(argv) > 1 else "build-m4f/bin/hhv_vector_runner.elf")
    for tool in ("arm-none-eabi-size", "arm-none-eabi-nm"):
        if shutil.which(tool) is None:
            print(f"footprint: {tool} not found; install gcc-arm-none-eabi", file=sys.stderr)
            return 2
    if not image.exists():
        print(f"footprint: {image} not found; build it with "
              "'cmake --preset cortex-m4f && cmake --build --preset cortex-m4f'", file=sys.stderr)
        return 2
    sizes = {}
    for line in subprocess.run(["arm-none-eabi-size", "-A", str(image)], capture_output=True,
                               text=True, check=True).stdout.splitlines():
        fields = line.split()
        if len(fields) == 3 and fields[1].isdigit():
            sizes[fields[0]] = int(fields[1])
    print("| section | bytes |\n|---|---:|")
    for name in SECTIONS:
        print(f"| `{name}` | {sizes.get(name, 0)} |")
    flash = sum(sizes.get(s, 0) for s in (".vectors", ".text", ".ARM.exidx", ".init_array", ".data"))
    ram = sum(sizes.get(s, 0) for s in (".stack", ".data", ".bss"))
    print(f"| flash (code + constants + .data image) | {flash} |")
    print(f"| RAM (.stack + .data + .bss) | {ram} |\n")

    totals = {name: 0 for name, _ in COMPONENTS}
    seen = set()
    listing = subprocess.run(["arm-none-eabi-nm", "-S", "-C", str(image)], capture_output=True,
                             text=True, check=True).stdout
    for line in listing.splitlines():
        fields = line.split(None, 3)
        # t/T code, r/R constants, w/W weak code, V weak objects (inline constexpr tables).
        if len(fields) < 4 or fields[2] not in "tTwWrRV" or fields[0] in seen:
            continue
        seen.add(fields[0])  # aliases (__aeabi_dadd = __adddf3) share an address
        name = fields[3]
        for component, matches in COMPONENTS:
            if matches(name):
                totals[component] += int(fields[1], 16)
                break
    print("| flash code by component | bytes |\n|---|---:|")
    for component, _ in COMPONENTS:
        print(f"| {component} | {totals[component]} |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
