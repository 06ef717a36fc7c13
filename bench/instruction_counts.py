#!/usr/bin/env python3
# Instruction counts per controller step and per α̂m choice (callgrind over hhv_optimiser_cost),
# and the CI gate that fails when they rise more than 10 % above bench/baseline.json.
"""Usage:
  bench/instruction_counts.py measure [--modes controller,map,optimal,thesis]  print the counts
  bench/instruction_counts.py gate                                           compare with baseline
  bench/instruction_counts.py refresh                                        rewrite the baseline

Environment: HHV_BIN (default build/bin), HHV_SHARED_DIR (default ../shared).
Counts are callgrind's Ir (instructions executed) inside the measured loop only
(client requests in bench/optimiser_cost.cpp, run with --collect-atstart=no): deterministic
for the same binary and inputs.
"""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
BASELINE = os.path.join(HERE, "baseline.json")
TOLERANCE = 0.10  # fail above baseline × 1.10
GATED = ("controller", "map", "optimal")  # the gate's modes (thesis is slow, not the ECU's code)


def fail(message):
    print(f"instruction_counts.py: {message}", file=sys.stderr)
    sys.exit(2)


def cycles():
    shared = os.environ.get("HHV_SHARED_DIR", "../shared")
    paths = [os.path.join(shared, "cycles", n) for n in ("nycccol.txt", "hwycol.txt")]
    for p in paths:
        if not os.path.isfile(p):
            fail(f"{p}: cycle file missing; set HHV_SHARED_DIR to the directory holding cycles/")
    return paths


def measure(mode):
    """Runs one mode under callgrind; returns its totals with instruction counts."""
    exe = os.path.join(os.environ.get("HHV_BIN", "build/bin"), "hhv_optimiser_cost")
    if not os.access(exe, os.X_OK):
        fail(f"{exe}: not built; run `cmake --build --preset default --target hhv_optimiser_cost`")
    if shutil.which("valgrind") is None:
        fail("valgrind not found; install it (tools/setup.sh installs the Debian package)")
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "callgrind.out")
        args = ["valgrind", "--tool=callgrind", "--collect-atstart=no",
                f"--callgrind-out-file={out}", exe, mode, "--cycle", *cycles()]
        run = subprocess.run(args, capture_output=True, text=True, timeout=300)
        if run.returncode != 0:
            last = (run.stderr.strip().splitlines() or ["(no output)"])[-1]
            fail(f"{' '.join(args)}: exit {run.returncode}: {last}")
        totals = json.loads(run.stdout.strip().splitlines()[-1])
        ir = None
        with open(out, encoding="utf-8") as f:
            for line in f:
                m = re.match(r"(?:summary|totals):\s+(\d+)", line)
                if m:
                    ir = int(m.group(1))
        if ir is None:
            fail(f"{out}: no summary line in callgrind's output")
    totals["instructions"] = ir
    totals["instructions_per_sample"] = ir / totals["samples"]
    if totals["searched"]:
        totals["instructions_per_searched_sample"] = ir / totals["searched"]
        totals["evaluations_per_searched_sample"] = (
            totals["searched_evaluations"] / totals["searched"])
    return totals


def main(argv):
    if len(argv) < 2 or argv[1] not in ("measure", "gate", "refresh"):
        fail("usage: instruction_counts.py measure [--modes a,b] | gate | refresh")
    if argv[1] == "measure":
        modes = ["controller", "map", "optimal", "thesis"]
        if len(argv) == 4 and argv[2] == "--modes":
            modes = argv[3].split(",")
        for mode in modes:
            print(json.dumps(measure(mode)))
        return 0
    counts = {mode: measure(mode) for mode in GATED}
    if argv[1] == "refresh":
        keep = ("samples", "searched", "searched_evaluations", "instructions",
                "instructions_per_sample", "instructions_per_searched_sample")
        with open(BASELINE, "w", encoding="utf-8") as f:
            json.dump({m: {k: c[k] for k in keep} for m, c in counts.items()}, f, indent=2)
            f.write("\n")
        print(f"wrote {BASELINE}")
        return 0
    try:
        with open(BASELINE, encoding="utf-8") as f:
            baseline = json.load(f)
    except (OSError, ValueError) as e:
        fail(f"{BASELINE}: {e}; run `bench/instruction_counts.py refresh`")
    failed = False
    for mode in GATED:
        if mode not in baseline:
            fail(f"{BASELINE}: no entry '{mode}'; run `bench/instruction_counts.py refresh`")
        now = counts[mode]["instructions_per_sample"]
        base = baseline[mode]["instructions_per_sample"]
        ratio = now / base
        verdict = "ok" if ratio <= 1 + TOLERANCE else "FAIL"
        print(f"{mode}: {now:.1f} instructions per sample, baseline {base:.1f} "
              f"({ratio:.3f}x, limit {1 + TOLERANCE:.2f}x) {verdict}")
        failed |= verdict == "FAIL"
    if failed:
        print("instructions per step rose more than 10 % above bench/baseline.json; if that is "
              "intended, run `bench/instruction_counts.py refresh` and commit the baseline",
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
