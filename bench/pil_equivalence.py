#!/usr/bin/env python3
# Benchmark: processor in the loop over whole cycles — `hhv pil` (the M4F image under QEMU, SLCAN
# on its UART) against `hhv run` (the host ECU): per-step agreement, latency, real-time factor.
"""Usage: bench/pil_equivalence.py [--cycles ECE15,NYCC,HWFET] [--shared DIR]

For each cycle: both runs in lockstep with --trace; from the traces, per step, the largest
|α̂m(image) − α̂m(host)|, the steps whose EcuState or CmdValid differ, the fuel difference; from
the PIL plant's trace, the latency from sending PLANT_SYNC to receiving ECU_COMMAND (p50, p99,
max); the PIL run's wall time and real-time factor. docs/pil.md quotes its output.
"""
import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile

SOURCE = pathlib.Path(__file__).resolve().parents[1]
HHV = pathlib.Path(os.environ.get("HHV_BIN", SOURCE / "build" / "bin")) / "hhv"
SYNC, COMMAND, STATUS = 0x080, 0x090, 0x190
FILES = {"NYCC": "nycccol.txt", "HWFET": "hwycol.txt"}


def frames(log):
    for line in log.read_text().splitlines():
        parts = line.split()
        if len(parts) == 3 and "#" in parts[2]:
            ident, data = parts[2].split("#")
            yield float(parts[0].strip("()")), int(ident, 16), bytes.fromhex(data)


def per_step(log, db):
    """{echo: (α̂m, CmdValid)}, [EcuState...], [SYNC→COMMAND latency s]."""
    commands, states, latency, sync_t = {}, [], [], None
    for t, ident, data in frames(log):
        if ident == SYNC:
            sync_t = t
        elif ident == COMMAND:
            m = db.decode_message(COMMAND, data, decode_choices=False)
            commands[m["CmdStepEcho"]] = (m["CmdMotorDisplacement"], m["CmdValid"])
            if sync_t is not None:
                latency.append(t - sync_t)
                sync_t = None
        elif ident == STATUS:
            states.append(db.decode_message(STATUS, data, decode_choices=False)["EcuState"])
    return commands, states, latency


def run(args, out):
    r = subprocess.run([str(HHV), *args, "--json", "--no-baseline", "--no-progress", "--trace",
                        str(out)], capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"pil_equivalence.py: error: hhv {' '.join(args)} failed: {r.stderr.strip()}")
    return json.loads(r.stdout)


def pct(values, q):
    s = sorted(values)
    return s[min(len(s) - 1, int(q * len(s)))] if s else float("nan")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", default="ECE15,NYCC,HWFET")
    ap.add_argument("--shared", type=pathlib.Path,
                    default=pathlib.Path(os.environ.get("HHV_SHARED_DIR", SOURCE.parent / "shared")))
    a = ap.parse_args()
    sys.path.insert(0, str(SOURCE / "tools"))
    import cantools  # noqa: PLC0415 (.venv)
    db = cantools.database.load_file(str(SOURCE / "can_dbc" / "hhv.dbc"))
    print(f"{'cycle':<7}{'steps':>7}{'max |da|':>10}{'state diff':>11}{'valid diff':>11}"
          f"{'fuel diff':>11}{'lat p50':>9}{'p99':>8}{'max':>8}{'wall':>9}{'RT':>7}")
    print(f"{'':<7}{'':>7}{'':>10}{'steps':>11}{'steps':>11}{'%':>11}{'ms':>9}{'ms':>8}{'ms':>8}"
          f"{'s':>9}{'x':>7}")
    for name in a.cycles.split(","):
        cycle = name if name not in FILES else str(a.shared / "cycles" / FILES[name])
        if name in FILES and not pathlib.Path(cycle).exists():
            print(f"{name:<7} skipped: {cycle} is absent", flush=True)
            continue
        with tempfile.TemporaryDirectory() as tmp:
            tmp = pathlib.Path(tmp)
            print(f"{name:<7} running …", end="\r", file=sys.stderr, flush=True)
            pil = run(["pil", "--cycle", cycle], tmp / "pil.log")
            host = run(["run", "--cycle", cycle], tmp / "host.log")
            mine, my_states, latency = per_step(tmp / "pil.log", db)
            theirs, their_states, _ = per_step(tmp / "host.log", db)
        common = sorted(set(mine) & set(theirs))
        worst = max((abs(mine[k][0] - theirs[k][0]) for k in common), default=float("nan"))
        valid = sum(mine[k][1] != theirs[k][1] for k in common) + abs(len(mine) - len(theirs))
        states = sum(x != y for x, y in zip(my_states, their_states)) + abs(len(my_states) - len(their_states))
        fuel = 100 * (pil["fuel_g"] - host["fuel_g"]) / host["fuel_g"]
        lost = pil["plant_bus"]["command_timeouts"] + pil["frames"]["dropped"] + pil["plant_bus"]["e2e_errors"]
        print(f"{name:<7}{pil['steps']:>7}{worst:>10.2e}{states:>11}{valid:>11}{fuel:>+11.4f}"
              f"{1e3 * pct(latency, 0.5):>9.2f}{1e3 * pct(latency, 0.99):>8.2f}"
              f"{1e3 * max(latency):>8.2f}{pil['wall_s']:>9.1f}{pil['duration_s'] / pil['wall_s']:>7.2f}"
              + (f"  ({lost} timeouts, drops or E2E errors)" if lost else ""), flush=True)


if __name__ == "__main__":
    main()
