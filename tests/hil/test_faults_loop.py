# Fault injection into the running closed loop on vcan0 (`hhv plant` + `hhv ecu` as processes):
# unknown-ID flood, spoofed ECU_COMMAND from a python-can peer, vcan0 down/up, ECU SIGKILL+restart.
"""Each case runs the short cycle with plant and ECU as two processes while something misbehaves.
Asserted: nothing crashes or hangs, the plant completes every step, and the reaction shows in the
plant's counters, the ECU_STATUS frames and the trace. Measured values go to docs/hil-faults.md."""
import collections
import subprocess
import threading
import time

import pytest

from conftest import (CYCLE_STEPS, DEGRADED, INIT, Recorder, data_id, e2e, finish, flags_set,
                      read_csv, record, start, with_large_receive_queue)


def pair(out, cycle_file, mode, ecu_args=(), plant_args=()):
    ecu = start(["ecu", "--bus", "vcan0", "--mode", mode, "--idle-timeout-s", "60", "--json",
                 *ecu_args], out, "ecu")
    time.sleep(0.5)
    plant = start(["plant", "--bus", "vcan0", "--mode", mode, "--cycle", cycle_file,
                   "--wait-ecu-s", "30", "--json", "--no-baseline", "--no-progress",
                   "--csv", out / "plant.csv", "--trace", out / "plant.log", *plant_args],
                  out, "plant")
    return ecu, plant


def states_of(db, messages):
    return [db.decode_message(m.arbitration_id, m.data, decode_choices=False)
            for m in messages if m.arbitration_id == 0x190]


def test_unknown_ids_flooding_at_full_rate(db, cycle_file, loopback, tmp_path):
    import can
    stop = threading.Event()
    sent = [0]

    def flood():
        bus = can.Bus(interface="socketcan", channel="vcan0")
        msgs = [can.Message(arbitration_id=i, is_extended_id=False, data=bytes(8))
                for i in (0x7FF, 0x555, 0x141)]
        while not stop.is_set():
            for m in msgs:
                try:
                    bus.send(m, timeout=0.01)
                    sent[0] += 1
                except can.CanError:
                    time.sleep(0.0005)  # transmit queue full: the flood is at full rate
        bus.shutdown()

    rec = Recorder("vcan0")
    flooder = threading.Thread(target=flood, daemon=True)
    flooder.start()
    time.sleep(0.5)
    ecu, plant = pair(tmp_path, cycle_file, "lockstep", plant_args=("--ecu-timeout-ms", "2000"))
    prc, pj, perr = finish(plant, tmp_path, "plant")
    erc, ej, eerr = finish(ecu, tmp_path, "ecu")
    stop.set()
    flooder.join(timeout=10)
    messages = rec.stop()
    assert prc == 0, perr
    assert erc == 0, eerr
    assert pj["steps"] == CYCLE_STEPS and ej["end_of_cycle"]
    unknown = sum(1 for m in messages if m.arbitration_id in (0x7FF, 0x555, 0x141))
    statuses = states_of(db, messages)
    degraded = sum(1 for s in statuses if s["EcuState"] == DEGRADED)
    row = {"flood_frames_sent": sent[0], "flood_frames_recorded": unknown,
           "plant_command_timeouts": pj["plant_bus"]["command_timeouts"],
           "plant_dropped": pj["frames"]["dropped"], "ecu_dropped": ej["frames"]["dropped"],
           "ecu_e2e_errors": ej["e2e_errors"], "degraded_status_frames": degraded,
           "fuel_equal_to_loopback": pj["fuel_g"] == loopback[0]["fuel_g"]}
    record("unknown_id_flood", row)
    assert unknown > CYCLE_STEPS, row   # the flood really shared the bus with the loop
    # Unknown IDs are dropped without a fault: if no HIL frame was lost, the run is the loopback.
    if pj["frames"]["dropped"] == 0 and ej["frames"]["dropped"] == 0 and ej["e2e_errors"] == 0:
        assert degraded == 0 and pj["fuel_g"] == loopback[0]["fuel_g"], row


@pytest.mark.parametrize("on_conflict", ["report", "fallback"])
def test_spoofed_swashplate_command_from_a_foreign_sender(db, cycle_file, loopback, tmp_path,
                                                          on_conflict):
    """A peer answers every PLANT_SYNC with its own ECU_COMMAND (CmdValid 1, α̂m = 1, the right
    step echo, a valid CRC, its own alive counter). CAN has no sender identity: the plant takes
    whichever E2E-valid command echoes the step, but the two interleaved alive-counter sequences
    give the second sender away (plant_bus.sender_conflicts, one stderr line); with
    --on-sender-conflict fallback the plant then commands α̂m = 0 instead."""
    import can
    stop = threading.Event()
    spoofed = [0]
    message = db.get_message_by_name("ECU_COMMAND")

    def spoof():
        # Only PLANT_SYNC reaches it (a kernel filter): a Python peer in the TCG VM that read
        # all seven frames of a step would fall behind a lockstep loop at ~1,000 steps/s.
        bus = with_large_receive_queue(can.Bus(interface="socketcan", channel="vcan0",
                                               can_filters=[{"can_id": 0x080, "can_mask": 0x7FF}]))
        counter = 0
        while not stop.is_set():
            m = bus.recv(timeout=0.1)
            if m is None or m.arbitration_id != 0x080:
                continue
            step = db.decode_message(0x080, m.data, decode_choices=False)["SyncStep"]
            raw = message.encode({"CmdCrc": 0, "CmdAliveCounter": 0, "CmdValid": 1,
                                  "CmdEngineStop": 0, "CmdMotorDisplacement": 1.0,
                                  "CmdStepEcho": step & 0xFFFF})
            data = e2e.protect(bytes(raw), data_id(db, "ECU_COMMAND"), counter)
            counter = (counter + 1) & 0x0F
            bus.send(can.Message(arbitration_id=0x090, is_extended_id=False, data=data))
            spoofed[0] += 1
        bus.shutdown()

    spoofer = threading.Thread(target=spoof, daemon=True)
    spoofer.start()
    time.sleep(0.5)
    ecu, plant = pair(tmp_path, cycle_file, "lockstep",
                      plant_args=("--ecu-timeout-ms", "2000", "--on-sender-conflict", on_conflict))
    prc, pj, perr = finish(plant, tmp_path, "plant")
    erc, ej, eerr = finish(ecu, tmp_path, "ecu")
    stop.set()
    spoofer.join(timeout=10)
    assert prc == 0, perr
    assert erc == 0, eerr
    assert pj["steps"] == CYCLE_STEPS
    rows = read_csv(tmp_path / "plant.csv")
    ref_rows = loopback[1]
    differ = sum(1 for a, b in zip(rows, ref_rows) if a["motor_cmd"] != b["motor_cmd"])
    bus = pj["plant_bus"]
    row = {"spoofed_frames": spoofed[0], "plant_e2e_errors": bus["e2e_errors"],
           "commands_accepted": bus["commands_accepted"], "steps_with_other_command": differ,
           "cvt_active_share": pj["cvt_active_share"],
           "loopback_cvt_active_share": loopback[0]["cvt_active_share"],
           "sender_conflicts": bus["sender_conflicts"],
           "sender_evidence_frames": bus["sender_evidence_frames"],
           "sender_conflict_steps": bus["sender_conflict_steps"],
           "ecu_e2e_errors": ej["e2e_errors"]}
    record(f"spoofed_command_{on_conflict}", row)
    assert spoofed[0] > CYCLE_STEPS / 2, row
    # The jumps of the interleaved counter sequences are seen and counted...
    assert bus["e2e_errors"] > 0, row
    # ...and read as a second sender, said once on stderr.
    assert bus["sender_conflicts"] >= 1 and bus["sender_evidence_frames"] > CYCLE_STEPS / 4, row
    assert perr.count("more than one node sends ECU_COMMAND") == 1, perr
    if on_conflict == "fallback":
        # α̂m = 0 while the spoofer is on the bus. The ECU alone never engages the CVT on this
        # cycle (α̂m = 0 throughout), so any step commanded above 0 is the spoofer's: at most
        # the few before the first detection.
        assert bus["sender_conflict_steps"] > CYCLE_STEPS * 0.5, row
        assert all(float(r["motor_cmd"]) == 0.0 for r in ref_rows), "the reference changed"
        spoofed_steps = sum(1 for r in rows if float(r["motor_cmd"]) > 0.0)
        assert spoofed_steps <= 5, (spoofed_steps, row)
    else:
        assert bus["sender_conflict_steps"] == 0, row
    # The ECU itself is not disturbed (it ignores ECU_COMMAND frames on the bus).
    assert ej["e2e_errors"] == 0 and ej["degraded_entries"] == 0, row


def test_interface_down_and_up_mid_run(db, cycle_file, tmp_path):
    rec = Recorder("vcan0")
    ecu, plant = pair(tmp_path, cycle_file, "realtime")
    time.sleep(6.0)
    subprocess.run(["ip", "link", "set", "down", "vcan0"], check=True)
    time.sleep(0.5)
    subprocess.run(["ip", "link", "set", "up", "vcan0"], check=True)
    prc, pj, perr = finish(plant, tmp_path, "plant")
    erc, ej, eerr = finish(ecu, tmp_path, "ecu")
    messages = rec.stop()
    row = {"plant_rc": prc, "ecu_rc": erc, "plant_err": perr.strip()[-300:],
           "ecu_err": eerr.strip()[-300:]}
    if pj:
        row.update(steps=pj["steps"], command_timeouts=pj["plant_bus"]["command_timeouts"],
                   command_timeout_steps=pj["plant_bus"]["command_timeout_steps"],
                   plant_dropped=pj["frames"]["dropped"])
    if ej:
        row.update(ecu_degraded_entries=ej["degraded_entries"], ecu_timeouts=ej["timeouts"],
                   ecu_dropped=ej["frames"]["dropped"])
    statuses = states_of(db, messages)
    row["status_states_seen"] = sorted({s["EcuState"] for s in statuses})
    row["recorder_link_errors"] = rec.link_errors
    stamps = [m.timestamp for m in messages if m.arbitration_id == 0x190]
    row["status_gap_s"] = max(b - a for a, b in zip(stamps, stamps[1:]))
    record("interface_down_up", row)
    assert prc == 0 and erc == 0, row
    assert pj["steps"] == CYCLE_STEPS and ej["end_of_cycle"], row
    # 0.5 s without a bus: the plant falls back to α̂m = 0, the ECU times its inputs out.
    assert pj["plant_bus"]["command_timeouts"] >= 1, row
    assert ej["timeouts"] >= 1 and ej["degraded_entries"] >= 1, row
    assert DEGRADED in row["status_states_seen"], row
    assert row["status_gap_s"] >= 0.4, row   # no ECU_STATUS while vcan0 was down
    # Frames flow again after `ip link set up`: the ECU answered to the end of the cycle.
    assert ej["last_sync_step"] == CYCLE_STEPS - 1, row


def test_ecu_killed_and_restarted(db, cycle_file, tmp_path):
    rec = Recorder("vcan0")
    ecu, plant = pair(tmp_path, cycle_file, "realtime")
    time.sleep(6.0)
    ecu.kill()
    assert ecu.wait(timeout=10) == -9
    time.sleep(1.0)
    (tmp_path / "first_ecu.err").write_text((tmp_path / "ecu.err").read_text())
    ecu2 = start(["ecu", "--bus", "vcan0", "--mode", "realtime", "--idle-timeout-s", "60",
                  "--json"], tmp_path, "ecu2")
    prc, pj, perr = finish(plant, tmp_path, "plant")
    erc, ej, eerr = finish(ecu2, tmp_path, "ecu2")
    messages = rec.stop()
    assert prc == 0, perr
    assert erc == 0, eerr
    assert pj["steps"] == CYCLE_STEPS and ej["end_of_cycle"]
    bus = pj["plant_bus"]
    # The second ECU's ECU_STATUS: after a gap of about the 1 s without an ECU, its alive
    # counter restarts at 0 and it starts from INIT (leaving it within its first steps).
    status = [m for m in messages if m.arbitration_id == 0x190]
    gaps = [(b.timestamp - a.timestamp, i + 1) for i, (a, b) in enumerate(zip(status, status[1:]))]
    gap_s, first_new = max(gaps)
    after = states_of(db, status[first_new:first_new + 20])
    row = {"command_timeouts": bus["command_timeouts"],
           "command_timeout_steps": bus["command_timeout_steps"],
           "plant_e2e_errors": bus["e2e_errors"], "ecu2_steps": ej["steps"],
           "ecu2_state_share": ej["controller_state_share"], "status_gap_s": gap_s,
           "states_after_restart": [s["EcuState"] for s in after],
           "first_counter_after_restart": after[0]["StatAliveCounter"]}
    record("ecu_killed_restarted", row)
    assert bus["command_timeouts"] >= 1, row
    assert gap_s >= 0.9, row
    assert after[0]["StatAliveCounter"] == 0, row
    assert after[0]["EcuState"] != 2, row   # never ACTIVE straight away: INIT/STANDBY first
    # Joining a running plant is no fault: no flag and no DEGRADED in its first 20 steps.
    assert all(not flags_set(s) for s in after), [flags_set(s) for s in after]
    assert DEGRADED not in row["states_after_restart"], row
    # (Later in the run a loaded VM may miss real-time deadlines: those timeouts are genuine.)
    # At least the ~1 s without an ECU (100 steps) falls back to α̂m = 0; then the plant picks
    # the new ECU up and it answers to the end of the cycle (about 15 of the 23 s).
    assert bus["command_timeout_steps"] >= 80, row
    assert ej["steps"] >= 1000 and ej["last_sync_step"] == CYCLE_STEPS - 1, row
    assert "the controller did not answer" in perr
