# The accumulator mode on real vcan0: `hhv plant --accumulator` and `hhv ecu --accumulator` as two
# processes in lockstep equal the loopback `hhv run --accumulator`; no frame lost, E2E, step order.
"""HIL closed loop in the accumulator mode (docs/accumulator.md) on vcan0, inside tools/vcan-vm.

Lockstep on the short cycle: the plant's results (fuel, distance, the whole `accumulator` section
of its JSON: SOC end, engine_off_s, stops, ...) and every column its CSV fills (soc, accumulator
pressure, engine_running, alpha_hat_m, fuel, ...) are equal (==) to the loopback run's; the ECU's
side of each step (EnergyMode, CmdEngineStop, EcuState, ECU_ENERGY's equivalence factor), read from
the python-can recording, equals the loopback run's CSV columns; every ECU frame is byte for byte
the loopback trace's. On the bus: nine messages, alive counters continuous per message incl.
PLANT_ACCUM (0x140) and ECU_ENERGY (0x150), counts = steps, CRCs valid (tools/hhv_trace/e2e.py),
each node's frames in the contract's order every step, ECU_COMMAND k after PLANT_SYNC k."""
import collections

import pytest

from conftest import (ACCUMULATOR_MESSAGES, CYCLE_STEPS, ECU_STEP_ACCUMULATOR,
                      PLANT_STEP_ACCUMULATOR, check_candump, check_frames, read_csv, run_pair)

ACCUMULATOR = ("--accumulator",)
PLANT_SENDS = set(PLANT_STEP_ACCUMULATOR)
# Columns only the accumulator mode writes, which the plant fills itself (hhv plant has no ECU).
ACCUMULATOR_COLUMNS = {"soc", "accumulator_pressure_Pa", "regen_torque_Nm", "engine_running"}


@pytest.fixture(scope="module")
def accumulator_lockstep(cycle_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("accumulator_lockstep")
    return (out,) + run_pair(out, cycle_file, "lockstep", extra_plant=ACCUMULATOR,
                             extra_ecu=ACCUMULATOR)


def names_of(db, messages):
    return [db.get_message_by_frame_id(m.arbitration_id).name for m in messages]


def decoded(db, messages, name):
    """Every recorded frame of `name`, decoded (choices as numbers), in order."""
    frame_id = db.get_message_by_name(name).frame_id
    return [db.decode_message(m.arbitration_id, m.data, decode_choices=False)
            for m in messages if m.arbitration_id == frame_id]


def without_e2e(db, m):
    """A frame's signals without its E2E CRC (byte 0) and alive counter (low nibble of byte 1)."""
    d = db.decode_message(m.arbitration_id, m.data, decode_choices=False)
    message = db.get_message_by_frame_id(m.arbitration_id)
    e2e_fields = {s.name for s in message.signals if s.start in (0, 8) and s.length in (8, 4)}
    return {k: v for k, v in d.items() if k not in e2e_fields}


def test_accumulator_pair_equals_the_loopback_run(accumulator_lockstep, loopback_accumulator, db):
    out, plant, ecu, messages, _ = accumulator_lockstep
    ref, ref_rows, _ = loopback_accumulator
    assert plant["steps"] == CYCLE_STEPS == ref["steps"]
    assert ecu["end_of_cycle"] and ecu["last_sync_step"] == CYCLE_STEPS - 1
    assert plant["plant_bus"]["command_timeouts"] == 0
    assert plant["fuel_g"] == ref["fuel_g"]
    assert plant["distance_m"] == ref["distance_m"]
    # The whole accumulator section: SOC start/end, engine_off_s, stops/starts, pressures, ...
    assert plant["accumulator"] == ref["accumulator"]
    assert ref["accumulator"]["engine_off_s"] > 0 and ref["accumulator"]["engine_stops"] >= 1
    rows = read_csv(out / "plant.csv")
    assert len(rows) == len(ref_rows) == CYCLE_STEPS
    filled = [c for c in rows[0] if rows[0][c] != ""]
    assert ACCUMULATOR_COLUMNS | {"motor_cmd", "motor_actual", "fuel_g"} <= set(filled), filled
    for column in filled:
        assert [r[column] for r in rows] == [r[column] for r in ref_rows], column
    # The ECU's side of every step, from the frames it sent on vcan0 (hhv plant's CSV leaves the
    # ecu_* and energy columns empty: the controller is another process).
    assert ecu["steps"] == CYCLE_STEPS
    mode_names = db.get_message_by_name("ECU_ENERGY").get_signal_by_name("EnergyMode").choices
    state_names = db.get_message_by_name("ECU_STATUS").get_signal_by_name("EcuState").choices
    commands = decoded(db, messages, "ECU_COMMAND")
    energy = decoded(db, messages, "ECU_ENERGY")
    status = decoded(db, messages, "ECU_STATUS")
    assert [c["CmdStepEcho"] for c in commands] == list(range(CYCLE_STEPS))
    assert [str(mode_names[e["EnergyMode"]]) for e in energy] == [r["energy_mode"] for r in ref_rows]
    assert [str(c["CmdEngineStop"]) for c in commands] == [r["engine_stop_cmd"] for r in ref_rows]
    assert [str(state_names[s["EcuState"]]) for s in status] == [r["ecu_state"] for r in ref_rows]
    # EquivalenceFactor has a 0.001 LSB: within half of it (and a rounding margin) of the double.
    worst = max(abs(e["EquivalenceFactor"] - float(r["equivalence_factor"]))
                for e, r in zip(energy, ref_rows))
    assert worst <= 0.0005 + 1e-9, worst
    # The modes the cycle exercises: the comparison above is not of a constant.
    assert {"ASSIST", "MOTOR_ONLY", "REGENERATING", "STANDING_ENGINE_OFF"} <= \
        {r["energy_mode"] for r in ref_rows}


def test_accumulator_frames_equal_the_loopback_trace(accumulator_lockstep, loopback_accumulator,
                                                     db):
    """Per message, the frames on vcan0 are the loopback trace's: the ECU's byte for byte; the
    plant's by value (a plant that had to repeat step 0 while waiting for the ECU re-sends it
    with fresh alive counters, so its bytes shift; its last CYCLE_STEPS frames must match)."""
    import can
    _, _, _, messages, _ = accumulator_lockstep
    ref = list(can.LogReader(str(loopback_accumulator[2])))
    by_name = collections.defaultdict(list)
    ref_by_name = collections.defaultdict(list)
    for m, name in zip(messages, names_of(db, messages)):
        by_name[name].append(m)
    for m, name in zip(ref, names_of(db, ref)):
        ref_by_name[name].append(m)
    assert set(by_name) == set(ref_by_name) == set(ACCUMULATOR_MESSAGES)
    for name in ACCUMULATOR_MESSAGES:
        got, want = by_name[name], ref_by_name[name]
        assert len(want) == CYCLE_STEPS, name
        if name in PLANT_SENDS:
            assert len(got) >= CYCLE_STEPS, name
            got = got[len(got) - CYCLE_STEPS:]
            assert [without_e2e(db, m) for m in got] == [without_e2e(db, m) for m in want], name
        else:
            assert [bytes(m.data) for m in got] == [bytes(m.data) for m in want], name


def test_accumulator_no_frame_lost_e2e_valid_and_step_order(accumulator_lockstep, db):
    out, plant, ecu, messages, candump_lines = accumulator_lockstep
    per_id = check_frames(db, messages, plant, ecu, expected=ACCUMULATOR_MESSAGES)
    assert plant["plant_bus"]["e2e_errors"] == 0 and ecu["e2e_errors"] == 0
    # Counts = steps: one of each ECU message per ECU step (= every step of the cycle), one of each
    # plant message per PLANT_SYNC (step 0 again while the plant waited for the ECU, if it did).
    assert ecu["steps"] == CYCLE_STEPS
    for name in ECU_STEP_ACCUMULATOR:
        assert per_id[name] == CYCLE_STEPS, (name, per_id)
    assert per_id["PLANT_SYNC"] >= CYCLE_STEPS
    for name in PLANT_STEP_ACCUMULATOR:
        assert per_id[name] == per_id["PLANT_SYNC"], (name, per_id)
    # Order within each node: every step is exactly the contract's sequence (a node's frames
    # reach a receiver in the order it sent them; the two nodes' frames may interleave).
    names = names_of(db, messages)
    plant_seq = [n for n in names if n in PLANT_SENDS]
    ecu_seq = [n for n in names if n not in PLANT_SENDS]
    assert plant_seq == list(PLANT_STEP_ACCUMULATOR) * per_id["PLANT_SYNC"]
    assert ecu_seq == list(ECU_STEP_ACCUMULATOR) * CYCLE_STEPS
    # Across the nodes, cause before effect: the ECU_COMMAND answering step k comes after the
    # (last) PLANT_SYNC of step k in the recording.
    sync_at, command_at = {}, {}
    for i, m in enumerate(messages):
        if m.arbitration_id == 0x080:
            sync_at[db.decode_message(0x080, m.data)["SyncStep"]] = i
        elif m.arbitration_id == 0x090:
            command_at[db.decode_message(0x090, m.data)["CmdStepEcho"]] = i
    assert sorted(command_at) == list(range(CYCLE_STEPS))
    late = [k for k in command_at if not sync_at[k] < command_at[k]]
    assert not late, late[:5]
    check_candump(messages, candump_lines)
