#!/usr/bin/env python3
# Instructions per controller step of the Cortex-M4F image under QEMU -icount shift=0: median,
# 99th percentile and worst case, over a lockstep run of a whole drive cycle (MCU harness).
"""Usage: bench/mcu_step_cost.py [--cycle FILE] [--seconds N] [--image ELF] [--keep DIR]

Writes a controller vector with tests/mcu/make_vector.py's controller_records (10 ms lockstep
frames + one `step` per 10 ms), runs build-m4f/bin/hhv_vector_runner.elf under
`qemu-system-arm -M mps2-an386 -icount shift=0` with --cycles, and prints one JSON line per
group (all steps; steps that ran the optimiser) with instructions = SysTick ticks × 40.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(HERE)
INSTRUCTIONS_PER_TICK = 40  # QEMU mps2 SysTick at 25 MHz, -icount shift=0: 1 instruction = 1 ns


def fail(message):
    print(f"mcu_step_cost.py: {message}", file=sys.stderr)
    sys.exit(2)


def summary(name, values):
    values = sorted(values)
    if not values:
        return {"group": name, "steps": 0}
    p99 = values[min(len(values) - 1, int(0.99 * len(values)))]
    return {"group": name, "steps": len(values),
            "median_instructions": statistics.median(values) * INSTRUCTIONS_PER_TICK,
            "p99_instructions": p99 * INSTRUCTIONS_PER_TICK,
            "max_instructions": values[-1] * INSTRUCTIONS_PER_TICK,
            "mean_instructions": round(statistics.fmean(values) * INSTRUCTIONS_PER_TICK)}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--cycle", default=os.path.join(SOURCE, "..", "shared", "cycles", "hwycol.txt"))
    p.add_argument("--seconds", type=float, default=None, help="default: the whole cycle")
    p.add_argument("--image", default=os.path.join(SOURCE, "build-m4f", "bin",
                                                   "hhv_vector_runner.elf"))
    p.add_argument("--keep", default=None, help="keep vector and output in this directory")
    args = p.parse_args()
    if not os.path.isfile(args.image):
        fail(f"{args.image}: no image; run `cmake --build --preset cortex-m4f`")
    sys.path.insert(0, os.path.join(SOURCE, "tests", "mcu"))
    sys.path.insert(0, os.path.join(SOURCE, "tools"))
    import make_vector as mv  # noqa: E402 (the harness' generator)
    try:
        samples = mv.read_epa_cycle(args.cycle)
    except (OSError, ValueError) as e:
        fail(f"{args.cycle}: {e}")
    seconds = args.seconds if args.seconds is not None else samples[-1][0] - samples[0][0]
    work = args.keep or tempfile.mkdtemp(prefix="hhv-mcu-cost-")
    os.makedirs(work, exist_ok=True)
    vector = os.path.join(work, "controller.txt")
    with open(vector, "w", encoding="ascii") as f:
        mv.write_vector(f, mv.controller_records(samples, samples[0][0], seconds))
    out = os.path.join(work, "controller.out")
    cmd = ["qemu-system-arm", "-M", "mps2-an386", "-cpu", "cortex-m4", "-nographic",
           "-serial", "null", "-monitor", "none", "-icount", "shift=0",
           "-semihosting-config", "enable=on,target=native", "-kernel", args.image,
           "-append", f"{vector} --cycles"]
    with open(out, "w", encoding="ascii") as f:
        run = subprocess.run(cmd, stdout=f, stderr=subprocess.PIPE, text=True, timeout=1800)
    if run.returncode != 0:
        fail(f"qemu exit {run.returncode}: {(run.stderr.strip().splitlines() or [''])[-1]}")
    steps, searched = [], []
    with open(out, encoding="ascii") as f:
        for line in f:
            fields = line.split()
            if len(fields) < 2 or fields[1] != "step":
                continue
            values = dict(x.split("=", 1) for x in fields[2:] if "=" in x)
            ticks = int(values["cycles"])
            steps.append(ticks)
            if int(values.get("evaluations", "0")) > 0:
                searched.append(ticks)
    if not steps:
        fail(f"{out}: no step records with cycles=")
    print(json.dumps(summary("all steps", steps)))
    print(json.dumps(summary("steps with a model evaluation", searched)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
