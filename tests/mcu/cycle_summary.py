#!/usr/bin/env python3
# Summarises the `cycles=` of a vector runner output (run with --cycles): ticks per record
# kind and model-evaluation count; under QEMU -icount shift=0 one SysTick tick = 40 instructions.
"""Usage: cycle_summary.py RUNNER_OUTPUT"""
import collections
import sys

# QEMU mps2: SysTick counts the 25 MHz SYSCLK; -icount shift=0 makes one instruction 1 ns.
INSTRUCTIONS_PER_TICK = 40


def main(argv):
    if len(argv) != 2:
        print("usage: cycle_summary.py RUNNER_OUTPUT (from hhv_vector_runner VECTOR --cycles)",
              file=sys.stderr)
        return 2
    try:
        lines = open(argv[1], encoding="ascii").read().splitlines()
    except OSError as error:
        print(f"cycle_summary: {error.filename}: {error.strerror}", file=sys.stderr)
        return 2
    if not lines or "cycles=" not in lines[0]:
        print(f"cycle_summary: {argv[1]}: no cycle counts; run the runner with --cycles",
              file=sys.stderr)
        return 2
    unit = lines[0].rsplit("cycles=", 1)[1]
    groups = collections.defaultdict(list)
    for line in lines[1:]:
        fields = line.split()
        values = dict(f.split("=", 1) for f in fields[2:] if "=" in f)
        if "cycles" not in values:
            continue
        key = fields[1] + (f" ({values['evaluations']} evaluations)" if "evaluations" in values else "")
        groups[key].append(int(values["cycles"]))
    print(f"| record | n | mean {unit} | min | max |"
          + (" ≈ instructions (mean) |" if unit == "systick" else ""))
    print("|---|---:|---:|---:|---:|" + ("---:|" if unit == "systick" else ""))
    for key in sorted(groups):
        c = groups[key]
        mean = sum(c) / len(c)
        row = f"| {key} | {len(c)} | {mean:.1f} | {min(c)} | {max(c)} |"
        if unit == "systick":
            row += f" {mean * INSTRUCTIONS_PER_TICK:.0f} |"
        print(row)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
