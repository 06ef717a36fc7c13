# Fault injection against `hhv ecu` alone on vcan0: python-can plays the plant (every frame, CRC,
# counter, DLC and range under test control) and reads the reaction back from ECU_STATUS/COMMAND.
"""Each case: 30 good steps at an operating point where the controller commands α̂m ≈ 0.97 (ACTIVE),
then the fault, then good steps again. Asserted from the ECU's own frames: the fault flag, entry
into DEGRADED, the ramp of the command to 0 at degraded_ramp_per_s (10 /s = 0.1 per 10 ms step),
recovery after recovery_good_steps (10) good steps, back to ACTIVE; the ECU exits cleanly. The
numbers are docs/controller.md's defaults; measured values go to docs/hil-faults.md."""
import math
import time

import pytest

from conftest import DEGRADED, STANDBY, ACTIVE, PlantPeer, finish, flags_set, record, start

STEP_S = 0.010
DEGRADED_RAMP_PER_S = 10.0       # ControllerCalibration::degraded_ramp_per_s
RECOVERY_GOOD_STEPS = 10         # ControllerCalibration::recovery_good_steps
TIMEOUT_STEPS = 3                # 30 ms input timeout = 3 steps; lost when older than that

PRE, POST = 30, 45


def run_case(db, point, tmp_path, name, fault, fault_steps, sync_faulted=False):
    """Drives `hhv ecu` through PRE good steps, `fault_steps` with fault(rel) -> faults dict, POST
    good steps and an END_OF_CYCLE step. Returns (history [(k, command, status)], ecu json)."""
    ecu = start(["ecu", "--bus", "vcan0", "--idle-timeout-s", "30", "--json",
                 "--trace", tmp_path / "ecu.log"], tmp_path, "ecu")
    peer = PlantPeer(db, "vcan0", point)
    try:
        time.sleep(0.3)
        for _ in range(40):  # step 0 until the ECU listens (fresh counters each time)
            if peer.step(0, wait_s=0.5) is not None:
                break
        else:
            pytest.fail("hhv ecu never answered step 0")
        history = []
        total = PRE + fault_steps + POST
        for k in range(1, total):
            rel = k - PRE
            faults = fault(rel) if 0 <= rel < fault_steps else None
            ans = peer.step(k, faults, wait_s=0.3 if (faults and sync_faulted) else 5.0)
            if ans is None and not (faults and sync_faulted):
                pytest.fail(f"{name}: hhv ecu did not answer step {k} (a hang or a crash?)")
            history.append((k,) + (ans if ans else (None, None)))
        assert peer.step(total, phase="END_OF_CYCLE") is not None
    finally:
        peer.close()
    rc, ej, err = finish(ecu, tmp_path, "ecu", timeout=60)
    assert rc == 0, f"hhv ecu exited {rc}: {err}"
    assert ej["end_of_cycle"], ej
    return history, ej


def reaction(history, fault_steps):
    """Measured: steps from the fault's first step to DEGRADED and to command 0, good steps until
    DEGRADED is left, steps until ACTIVE again, flags seen."""
    by_rel = {k - PRE: (c, s) for k, c, s in history}
    before_c, before_s = by_rel[-1]
    # The point engages the CVT fully (ACTIVE, α̂m = 1) with the committed controller; if a
    # controller change keeps it in STANDBY, everything but the ramp is still checked.
    assert before_s["EcuState"] in (STANDBY, ACTIVE) and not flags_set(before_s), before_s
    before_state, before_cmd = before_s["EcuState"], before_c["CmdMotorDisplacement"]
    first = lambda pred, start=0: next((r for r in sorted(by_rel) if r >= start  # noqa: E731
                                        and by_rel[r][1] is not None and pred(*by_rel[r])), None)
    to_degraded = first(lambda c, s: s["EcuState"] == DEGRADED)
    to_zero = first(lambda c, s: c["CmdMotorDisplacement"] == 0)
    left = first(lambda c, s: s["EcuState"] != DEGRADED, start=(to_degraded or 0))
    active = first(lambda c, s: s["EcuState"] == before_state, start=(left or 0))
    flags = sorted({f for r, (c, s) in by_rel.items() if s is not None and r >= 0
                    for f in flags_set(s)})
    ramp = [round(by_rel[r][0]["CmdMotorDisplacement"], 4)
            for r in range(to_degraded or 0, (to_zero or 0) + 1) if by_rel[r][0] is not None]
    # The first step after the fault in which every input is valid again.
    good_from = first(lambda c, s: not flags_set(s), start=fault_steps)
    return {"state_before": before_state, "command_before": before_cmd,
            "fault_steps": fault_steps, "steps_to_degraded": to_degraded,
            "steps_to_command_0": to_zero, "ramp": ramp, "flags": flags,
            "recovery_good_steps": None if left is None or good_from is None
            else left - good_from + 1,
            "steps_until_active_again": None if active is None else active - (fault_steps - 1)}


def check(m, flag, detect_within=0, fault_steps=1):
    assert flag in m["flags"], m
    assert m["steps_to_degraded"] is not None and m["steps_to_degraded"] <= detect_within, m
    assert m["steps_to_command_0"] is not None, m
    per_step = DEGRADED_RAMP_PER_S * STEP_S
    if m["command_before"] <= 0:
        print(f"note: command {m['command_before']} before the fault, no ramp to check")
    else:
        # From the step DEGRADED is entered the command falls by 0.1 a step (less on the last).
        steps = math.ceil(round(m["command_before"] / per_step, 6))
        assert m["steps_to_command_0"] - m["steps_to_degraded"] == steps - 1, m
    assert all(abs(b - a + min(per_step, a)) < 1e-3 for a, b in
               zip(m["ramp"], m["ramp"][1:])), m
    assert m["recovery_good_steps"] == RECOVERY_GOOD_STEPS, m
    assert m["steps_until_active_again"] is not None, m


def test_wrong_crc(db, active_point, tmp_path):
    history, ej = run_case(db, active_point, tmp_path, "crc",
                           lambda rel: {"PLANT_WHEEL": {"crc_ok": False}}, 1)
    m = reaction(history, 1)
    record("wrong_crc", m)
    check(m, "FltWheelCrc")
    assert ej["e2e_errors"] >= 1 and ej["degraded_entries"] == 1


def test_repeated_counter(db, active_point, tmp_path):
    history, ej = run_case(db, active_point, tmp_path, "repeat",
                           lambda rel: {"PLANT_DEMAND": {"counter_offset": -1}}, 1)
    m = reaction(history, 1)
    record("repeated_counter", m)
    check(m, "FltDemandCounter")


def test_skipped_counter(db, active_point, tmp_path):
    history, ej = run_case(db, active_point, tmp_path, "skip",
                           lambda rel: {"PLANT_ENGINE": {"counter_offset": 3}}, 1)
    m = reaction(history, 1)
    record("skipped_counter", m)
    check(m, "FltEngineCounter")


def test_out_of_range_value(db, active_point, tmp_path):
    # VehicleSpeed 100 m/s: encodable in the 16-bit field, outside the DBC range [-5, 60].
    history, ej = run_case(db, active_point, tmp_path, "range",
                           lambda rel: {"PLANT_WHEEL": {"values": {"VehicleSpeed": 100.0},
                                                        "strict": False}}, 1)
    m = reaction(history, 1)
    record("out_of_range", m)
    check(m, "FltWheelRange")


def test_wrong_dlc(db, active_point, tmp_path):
    history, ej = run_case(db, active_point, tmp_path, "dlc",
                           lambda rel: {"PLANT_CVT": {"dlc": 6}}, 1)
    m = reaction(history, 1)
    record("wrong_dlc", m)
    check(m, "FltCvtDlc")


def test_wheel_speed_frames_stopped(db, active_point, tmp_path):
    stopped = 12
    history, ej = run_case(db, active_point, tmp_path, "timeout",
                           lambda rel: {"PLANT_WHEEL": {"skip": True}}, stopped)
    m = reaction(history, stopped)
    record("wheel_frames_stopped", m)
    # Lost when the latest frame is more than 30 ms old. In lockstep a frame is stamped with the
    # ECU's clock when it arrives, the previous SYNC's time (sensor frames precede their SYNC), so
    # at the 3rd step without a frame (rel 2) the latest is 40 ms old: lost after 3 missed frames.
    check(m, "FltWheelTimeout", detect_within=TIMEOUT_STEPS, fault_steps=stopped)
    assert m["steps_to_degraded"] == TIMEOUT_STEPS - 1, m
    assert ej["timeouts"] >= 1


def test_plant_sync_with_wrong_crc_is_not_stepped(db, active_point, tmp_path):
    # A SYNC that fails E2E is dropped: the ECU does not step (no answer), then reports the fault.
    history, ej = run_case(db, active_point, tmp_path, "synccrc",
                           lambda rel: {"PLANT_SYNC": {"crc_ok": False}}, 1, sync_faulted=True)
    assert history[PRE - 1][1] is None  # step PRE got no answer
    m = reaction([h for h in history if h[1] is not None], 1)
    record("sync_wrong_crc", m)
    assert "FltSyncCrc" in m["flags"] and m["steps_to_degraded"] is not None, m
