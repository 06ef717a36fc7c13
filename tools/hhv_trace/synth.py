# Synthetic HIL-bus traces: every DBC message once per 10 ms step, encoded with cantools and
# E2E-protected, written with python-can — a run whose distance and fuel are known exactly.
"""Synthesis of hhv-hil CAN traces for tests and examples.

`steps(db, n, profile)` yields can.Message objects in the lockstep order of the contract
(PLANT_SYNC, plant sensor frames, ECU_COMMAND, ECU_STATUS), each message's alive counter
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
          start_time_s: float = 0.0) -> Iterator[can.Message]:
    """Yields the frames of `n_steps` lockstep steps (see the module doc)."""
    msgs = [db.get_message_by_name(name) for name in ORDER]
    counters = {name: 0 for name in ORDER}
    for k in range(n_steps):
        p = profile(k)
        t0 = start_time_s + k * STEP_S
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
            yield can.Message(timestamp=t0 + i * FRAME_SPACING_S, arbitration_id=m.frame_id,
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


def write(path: Path, messages: Iterable[can.Message]) -> int:
    """Writes `messages` with can.Logger (format by extension). Returns how many."""
    n = 0
    with can.Logger(str(path)) as writer:
        for msg in messages:
            writer.on_message_received(msg)
            n += 1
    return n
