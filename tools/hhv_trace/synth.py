# Synthetic HIL-bus traces: every DBC message once per 10 ms step, encoded with cantools and
# E2E-protected, written with python-can — a run whose distance and fuel are known exactly.
"""Synthesis of hhv-hil CAN traces for tests and examples.

`steps(db, n, profile)` yields can.Message objects in the lockstep order of the contract
(PLANT_SYNC, plant sensor frames, ECU_COMMAND, ECU_STATUS; `order=ORDER_ACCUMULATOR` for the
accumulator mode's PLANT_ACCUM and ECU_ENERGY too), each message's alive counter
counting 0..15, CRC per E2E. `profile(step)` returns {message: {signal: value}}; signals it
leaves out are 0 (SyncStep and SyncSimTime are filled in). `write(path, messages)` writes any
format python-can writes, by extension.
"""
from __future__ import annotations

from pathlib import Path
from typing import Callable, Dict, Iterable, Iterator

import can

from hhv_trace import e2e

STEP_S = 0.01
ORDER = ("PLANT_SYNC", "PLANT_WHEEL", "PLANT_DEMAND", "PLANT_ENGINE", "PLANT_CVT",
         "ECU_COMMAND", "ECU_STATUS")
# The accumulator mode's nine messages (docs/accumulator.md): PLANT_ACCUM and ECU_ENERGY added.
ORDER_ACCUMULATOR = ("PLANT_SYNC", "PLANT_WHEEL", "PLANT_DEMAND", "PLANT_ENGINE", "PLANT_CVT",
                     "PLANT_ACCUM", "ECU_COMMAND", "ECU_ENERGY", "ECU_STATUS")
FRAME_SPACING_S = 0.0003  # frames of one step follow each other at about one frame time


def _data_id(message) -> int:
    return int(message.dbc.attributes["E2EDataId"].value)


def encode(message, values: Dict[str, float], counter: int) -> bytes:
    """One E2E-protected payload of `message` (cantools Message): unset signals are 0."""
    full = {s.name: 0 for s in message.signals}
    full.update(values)
    raw = message.encode(full, scaling=True, strict=False)
    return e2e.protect(raw, _data_id(message), counter % 16)


def steps(db, n_steps: int, profile: Callable[[int], Dict[str, Dict[str, float]]],
          start_time_s: float = 0.0, log_step_s: float = STEP_S,
          order: Iterable[str] = ORDER) -> Iterator[can.Message]:
    """Yields the frames of `n_steps` lockstep steps (see the module doc). `log_step_s` is the
    log time between steps (10 ms in real time, less for a lockstep run faster than real time);
    `order` is the frame order within a step."""
    order = tuple(order)
    msgs = [db.get_message_by_name(name) for name in order]
    counters = {name: 0 for name in order}
    spacing = min(FRAME_SPACING_S, log_step_s / (2 * len(order)))
    for k in range(n_steps):
        p = profile(k)
        t0 = start_time_s + k * log_step_s
        for i, m in enumerate(msgs):
            values = dict(p.get(m.name, {}))
            if m.name == "PLANT_SYNC":
                values.setdefault("SyncStep", k)
                values.setdefault("SyncSimTime", (k * 10) % 65536)
                values.setdefault("SyncPhase", 1)
            if m.name == "ECU_COMMAND":
                values.setdefault("CmdStepEcho", k % 65536)
            data = encode(m, values, counters[m.name])
            counters[m.name] += 1
            yield can.Message(timestamp=t0 + i * spacing, arbitration_id=m.frame_id,
                              is_extended_id=False, dlc=8, data=data, channel=0)


def constant_run(speed_m_s: float, fuel_rate_g_s: float, alpha_hat_m: float = 0.5,
                 state: int = 2, engine_rpm: float = 2000.0, engine_torque_Nm: float = 150.0,
                 eff_pct: float = 25.0) -> Callable[[int], Dict[str, Dict[str, float]]]:
    """A profile holding every value constant (for a run with known distance and fuel)."""
    def profile(_k: int):
        return {
            "PLANT_WHEEL": {"VehicleSpeed": speed_m_s, "RearWheelSpeed": speed_m_s / 0.305},
            "PLANT_ENGINE": {"FuelRate": fuel_rate_g_s, "EngineSpeed": engine_rpm,
                             "EngineTorque": engine_torque_Nm, "EngineGear": 3},
            "PLANT_CVT": {"MotorSwashRatio": alpha_hat_m, "PumpSwashRatio": 0.5, "CvtPressure": 206.8},
            "ECU_COMMAND": {"CmdValid": 1, "CmdMotorDisplacement": alpha_hat_m},
            "ECU_STATUS": {"EcuState": state, "PredEffOverall": eff_pct, "PredEffConventional": eff_pct - 5},
        }
    return profile


def from_reference_samples(csv_path: Path, rpm_per_rad_s: float = 1 / 0.1047):
    """A profile replaying `hhv reference --samples CSV` (the thesis' quasi-static run): each
    sample's values hold for its dt (to the next sample) in 10 ms steps, so the trace's
    sample-and-hold sums equal the reference's own rectangle sums. Returns (n_steps, profile)."""
    import csv

    with open(csv_path, newline="") as f:
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]
    if not rows:
        raise ValueError(f"{csv_path}: no samples")
    step_rows = []
    for i, r in enumerate(rows):
        dt = rows[i + 1]["time_s"] - r["time_s"] if i + 1 < len(rows) else (
            r["time_s"] - rows[i - 1]["time_s"] if i else 1.0)
        step_rows.extend([i] * int(round(dt / STEP_S)))

    def profile(k: int):
        r = rows[step_rows[k]]
        v, a, alpha = r["speed_m_s"], r["accel_m_s2"], r["alpha_hat_m"]
        active = alpha > 0
        reason = 0 if active else (2 if v <= 0 else (3 if a < 0 else 4))
        return {
            "PLANT_WHEEL": {"VehicleSpeed": v, "RearWheelSpeed": v / 0.305},
            "PLANT_DEMAND": {"VehicleAccelDemand": a},
            "PLANT_ENGINE": {"EngineSpeed": r["engine_speed_rad_s"] * rpm_per_rad_s,
                             "EngineTorque": r["engine_torque_Nm"], "FuelRate": r["fuel_rate_g_s"]},
            "PLANT_CVT": {"MotorSwashRatio": alpha, "CvtPressure": 206.8},
            "ECU_COMMAND": {"CmdValid": 1, "CmdMotorDisplacement": alpha},
            "ECU_STATUS": {"EcuState": 2 if active else 1, "InactiveReason": reason,
                           "PredEffOverall": 100 * r["efficiency"],
                           "PredEffConventional": 100 * r["conventional_efficiency"]},
        }
    return len(step_rows), profile


def write(path: Path, messages: Iterable[can.Message]) -> int:
    """Writes `messages` with can.Logger (format by extension). Returns how many."""
    from hhv_trace.convert import close_writer

    n = 0
    writer = can.Logger(str(path))
    try:
        for msg in messages:
            writer.on_message_received(msg)
            n += 1
    finally:
        close_writer(writer)
    return n


def main(argv=None) -> int:
    """`python -m hhv_trace.synth --reference SAMPLES.csv -o OUT.log`: a trace replaying a
    reference run (for examples when no `hhv run` trace is at hand)."""
    import argparse
    import sys

    from hhv_trace.paths import default_dbc, load_dbc
    from hhv_trace.errors import TraceError

    ap = argparse.ArgumentParser(prog="python -m hhv_trace.synth")
    ap.add_argument("--reference", type=Path, required=True, help="CSV of `hhv reference --samples`")
    ap.add_argument("-o", "--output", type=Path, required=True, help="log to write (any python-can format)")
    ap.add_argument("--dbc", type=Path, default=None)
    args = ap.parse_args(argv)
    try:
        db = load_dbc(args.dbc or default_dbc())
        n, profile = from_reference_samples(args.reference)
    except (TraceError, OSError, ValueError, KeyError) as exc:
        print(f"synth: error: {exc}", file=sys.stderr)
        return 2
    print(f"{args.output}: {write(args.output, steps(db, n, profile))} frames", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
