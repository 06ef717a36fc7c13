# udsoncan over can-isotp (python-can) on real vcan0 as the tester of `hhv ecu` during a real-time
# closed-loop run with `hhv plant`: faults injected, DTCs and freeze frames read, cleared, a reset.
"""Issue 22 on vcan (docs/uds.md). Needs udsoncan and can-isotp in the virtualenv
(tools/requirements.txt; skipped without them) and vcan0 (run through tools/vcan-vm like the rest
of tests/hil).

`hhv ecu` and `hhv plant` run in real time on vcan0 over the short cycle. Mid-run a python-can
peer sends PLANT_WHEEL frames with a spoilt CRC and PLANT_DEMAND frames of DLC 5 for 0.3 s; the
tester then reads exactly the DTCs of those two checks and DEGRADED (confirmed), the CRC DTC's
freeze frame, clears them, sends hostile requests (unknown service, truncated, a service of the
extended session, a functional unknown service) and checks their negative responses (or none),
resets the ECU and sees it restart while the plant finishes its cycle. The bus load over the
tester's busiest second, at worst-case stuffing, stays under 30 %.
"""
import struct
import time

import pytest

from conftest import CYCLE_STEPS, Recorder, data_id, e2e, finish, start

FREEZE_FRAME = ">IBB7f"  # hhv::uds::encode_freeze_frame: SyncStep, state, gear, 7 floats
WHEEL_CRC, WHEEL_TIMEOUT, DEMAND_DLC, DEGRADED_DTC = 0xF00283, 0xF00287, 0xF00381, 0x1A0000
CONFIRMED, TEST_FAILED = 0x08, 0x01
FRAME_BITS_WORST = 135  # can_dbc/busload.py frame_bits_worst_case(8)


def not_jitter(dtcs):
    """The DTCs but DEGRADED and the timeouts: real time in a TCG VM misses a rare step, and a
    late frame is an input timeout for a step (DEGRADED for the recovery run after it)."""
    return sorted(d.id for d in dtcs if d.id != DEGRADED_DTC and (d.id & 0xFF) != 0x87)


def codecs():
    import udsoncan

    class Struct(udsoncan.DidCodec):
        def __init__(self, fmt):
            self.fmt = fmt

        def encode(self, *values):
            return struct.pack(self.fmt, *values)

        def decode(self, payload):
            return struct.unpack(self.fmt, payload)

        def __len__(self):
            return struct.calcsize(self.fmt)

    return {0xF195: udsoncan.AsciiCodec(13), 0xF186: Struct(">B"), 0xFD00: Struct(">I"),
            0xFD01: Struct(">fB"), 0xFD02: Struct(">BB"), 0xFD03: Struct(">f"),
            0xFD04: Struct(">II"), 0xFD10: Struct(FREEZE_FRAME)}


class Injector:
    """Sends spoilt plant frames on vcan0 every 5 ms while running."""

    def __init__(self, db):
        import can
        self.can = can
        self.db = db
        self.bus = can.Bus(interface="socketcan", channel="vcan0")
        self.sent = 0

    def frame(self, name, values):
        msg = self.db.get_message_by_name(name)
        fields = {s.name: 0 for s in msg.signals}
        fields.update(values)
        return bytearray(e2e.protect(bytes(msg.encode(fields, strict=True)), data_id(self.db, name), 0))

    def run_for(self, seconds):
        wheel = self.frame("PLANT_WHEEL", {"RearWheelSpeed": 10.0, "VehicleSpeed": 3.0})
        wheel[0] ^= 0x5A  # spoilt CRC
        demand = self.frame("PLANT_DEMAND", {"WheelTorqueDemand": 10.0, "VehicleAccelDemand": 0.1})
        until = time.monotonic() + seconds
        while time.monotonic() < until:
            self.bus.send(self.can.Message(arbitration_id=0x100, is_extended_id=False, data=bytes(wheel)))
            self.bus.send(self.can.Message(arbitration_id=0x110, is_extended_id=False,
                                           data=bytes(demand[:5]), dlc=5))
            self.sent += 2
            time.sleep(0.005)

    def close(self):
        self.bus.shutdown()


def worst_second_load_pct(messages):
    """Frames per sliding 1 s window, at worst-case stuffing, as % of 500 kbit/s."""
    stamps = sorted(m.timestamp for m in messages)
    best, j = 0, 0
    for i, t in enumerate(stamps):
        while stamps[j] < t - 1.0:
            j += 1
        best = max(best, i - j + 1)
    return best * FRAME_BITS_WORST / 500000 * 100


def test_udsoncan_reads_clears_and_resets_hhv_ecu_during_a_realtime_run(db, tmp_path, cycle_file):
    pytest.importorskip("udsoncan")
    pytest.importorskip("isotp")
    import can
    import isotp
    import udsoncan
    import udsoncan.exceptions
    from udsoncan.client import Client
    from udsoncan.connections import PythonIsoTpConnection
    from udsoncan.exceptions import NegativeResponseException

    out = tmp_path
    import logging
    log = logging.FileHandler(out / "isotp.log")
    log.setFormatter(logging.Formatter("%(relativeCreated)9.1f %(name)s %(levelname)s %(message)s"))
    for name in ("isotp", "UdsClient", "Connection"):
        logging.getLogger(name).addHandler(log)
        logging.getLogger(name).setLevel(logging.INFO)
    ecu = start(["ecu", "--bus", "vcan0", "--mode", "realtime", "--idle-timeout-s", "60", "--json"],
                out, "ecu")
    time.sleep(0.5)
    # The kernel hands the tester's Python ISO-TP stack only the server's frames: in a TCG VM a
    # Python thread that sees every plant frame falls seconds behind.
    bus = can.Bus(interface="socketcan", channel="vcan0",
                  can_filters=[{"can_id": 0x7E8, "can_mask": 0x7FF, "extended": False}])
    notifier = can.Notifier(bus, [])
    stack = isotp.NotifierBasedCanStack(
        bus, notifier, address=isotp.Address(isotp.AddressingMode.Normal_11bits, txid=0x7E0, rxid=0x7E8),
        params={"tx_padding": 0xCC, "blocksize": 0, "stmin": 0, "tx_data_min_length": 8,
                "rx_flowcontrol_timeout": 5000, "rx_consecutive_frame_timeout": 5000})
    config = dict(udsoncan.configs.default_client_config)
    # The tester keeps its own, generous P2: the server's P2 = 50 ms (from 0x10's answer) holds on
    # a real bench, but a TCG VM shared by five processes delays a step by more now and then.
    config.update({"data_identifiers": codecs(), "dtc_snapshot_did_size": 2,
                   "request_timeout": 10.0, "p2_timeout": 5.0, "p2_star_timeout": 10.0,
                   "use_server_timing": False})
    injector = Injector(db)
    functional = can.Bus(interface="socketcan", channel="vcan0")
    plant = None
    rec = None
    try:
        with Client(PythonIsoTpConnection(stack), config=config) as client:
            rec = Recorder("vcan0")
            # Before the plant: the server answers (the controller steps on its own clock) once
            # hhv ecu is up (a TCG VM may take a while to start it).
            version = None
            for attempt in range(10):
                try:
                    version = client.read_data_by_identifier_first(0xF195)
                    break
                except udsoncan.exceptions.TimeoutException:
                    continue
            uds_seen = [(hex(m.arbitration_id), bytes(m.data).hex()) for m in rec.snapshot()
                        if m.arbitration_id in (0x7DF, 0x7E0, 0x7E8)]
            assert version == "hhv-hil 0.1.0", (uds_seen[:20], (out / "ecu.err").read_text())
            print(f"hhv ecu answered at attempt {attempt + 1}")
            plant = start(["plant", "--bus", "vcan0", "--mode", "realtime", "--cycle", cycle_file,
                           "--ecu-timeout-ms", "2000", "--wait-ecu-s", "30", "--json",
                           "--no-baseline", "--no-progress"], out, "plant")
            time.sleep(3.0)
            client.clear_dtc(0xFFFFFF)
            time.sleep(0.5)
            assert not_jitter(client.get_dtc_by_status_mask(CONFIRMED).service_data.dtcs) == []
            # The plant's step just before the faults: the freeze frame must be of a later one (a
            # fixed bound would depend on how long the VM took to start the plant).
            step_before_faults = client.read_data_by_identifier_first(0xFD04)[0]
            injector.run_for(0.3)
            time.sleep(0.3)
            got = client.get_dtc_by_status_mask(CONFIRMED).service_data.dtcs
            assert not_jitter(got) == [WHEEL_CRC, DEMAND_DLC]
            assert DEGRADED_DTC in [d.id for d in got]
            snap = client.get_dtc_snapshot_by_dtc_number(WHEEL_CRC, record_number=1).service_data.dtcs[0]
            assert snap.id == WHEEL_CRC and len(snap.snapshots) == 1
            sync_step, state, gear, wheel, speed, torque, engine, pressure, soc, command = \
                snap.snapshots[0].data
            assert state == 3  # DEGRADED
            assert step_before_faults <= sync_step <= CYCLE_STEPS, (step_before_faults, sync_step)
            assert 0.0 <= speed < 10.0 and 150.0 < pressure < 260.0
            live_step = client.read_data_by_identifier_first(0xFD04)[0]
            assert sync_step < live_step
            client.clear_dtc(0xFFFFFF)
            time.sleep(0.2)
            assert not_jitter(client.get_dtc_by_status_mask(CONFIRMED | TEST_FAILED).service_data.dtcs) == []
            # Hostile requests: the negative responses of the standard.
            for request, expected in [(b"\x27\x01", b"\x7f\x27\x11"), (b"\x22\xfd", b"\x7f\x22\x13"),
                                      (b"\x85\x02", b"\x7f\x85\x7f"), (b"\x19\x42", b"\x7f\x19\x12"),
                                      (b"\x11\x01", b"\x7f\x11\x7e"), (b"\x14\x12\x34\x56", b"\x7f\x14\x31")]:
                client.conn.empty_rxqueue()
                client.conn.send(request)
                assert client.conn.wait_frame(timeout=2.0) == expected, request
            # Functional unknown service: no answer at all; functional TesterPresent: answered.
            client.conn.empty_rxqueue()
            functional.send(can.Message(arbitration_id=0x7DF, is_extended_id=False,
                                        data=b"\x02\x27\x01" + b"\xcc" * 5))
            assert client.conn.wait_frame(timeout=0.5) is None
            functional.send(can.Message(arbitration_id=0x7DF, is_extended_id=False,
                                        data=b"\x02\x3e\x00" + b"\xcc" * 5))
            assert client.conn.wait_frame(timeout=2.0) == b"\x7e\x00"
            # Extended session, DTC setting off and on, then a soft reset mid-run.
            client.change_session(3)
            with pytest.raises(NegativeResponseException) as refused:
                client.ecu_reset(2)
            assert refused.value.response.code == 0x12
            client.control_dtc_setting(2)
            client.control_dtc_setting(1)
            steps_before = client.read_data_by_identifier_first(0xFD04)[1]
            client.ecu_reset(3)
            time.sleep(0.3)
            sync_after, steps_after = client.read_data_by_identifier_first(0xFD04)
            assert steps_after < steps_before and steps_after < 100, (steps_before, steps_after)
            assert client.read_data_by_identifier_first(0xF186)[0] == 1  # default session again
            prc, pj, perr = finish(plant, out, "plant")
            erc, ej, eerr = finish(ecu, out, "ecu")
    except BaseException:
        if rec is not None:  # what the tester and the server said, for the failure report
            t0 = rec.snapshot()[0].timestamp if rec.snapshot() else 0.0
            for m in rec.snapshot():
                if m.arbitration_id in (0x7DF, 0x7E0, 0x7E8):
                    print(f"{m.timestamp - t0:9.4f} {m.arbitration_id:03X} {bytes(m.data).hex()}")
        print("".join((out / "isotp.log").read_text().splitlines(True)[-60:]))
        raise
    finally:
        injector.close()
        functional.shutdown()
        notifier.stop()
        bus.shutdown()
    messages = rec.stop() if rec else []
    assert prc == 0, perr
    assert erc == 0 and ej["end_of_cycle"], eerr
    assert pj["steps"] == CYCLE_STEPS
    # The reset costs the plant at most the steps the controller needs to restart (real time in
    # a TCG VM also loses a rare step without it). A step the ECU took late shows in its own
    # wake-up lateness: with the steps' timing both sides report, a starved VM is told apart
    # from a server that delays the control step (which it never does: tests/loop).
    timing = {side: {k: j["jitter"].get(k) for k in ("lateness_p99_us", "lateness_max_us", "overruns")}
              for side, j in (("plant", pj), ("ecu", ej)) if j.get("jitter")}
    print("plant_bus", pj["plant_bus"], "wake-up lateness", timing)
    # Beyond the reset's 10 steps, a timed-out step needs a wake-up at least a period late on
    # one side (JitterStats.overruns): the VM's scheduling, not the server (tests/loop shows 0
    # timed-out steps with a busier tester on the loopback bus).
    starved = sum(t["overruns"] for t in timing.values())
    assert pj["plant_bus"]["command_timeout_steps"] <= 10 + starved, (pj["plant_bus"], timing)
    diag = [m for m in messages if m.arbitration_id in (0x7DF, 0x7E0, 0x7E8)]
    assert diag, "no UDS frame recorded"
    assert all(m.dlc == 8 for m in diag)
    wheel_id = data_id(db, "PLANT_WHEEL")
    injected = [m for m in messages if m.dlc != 8 or (
        m.arbitration_id == 0x100 and m.data[0] != e2e.crc_of(bytes(m.data), wheel_id))]
    assert len(injected) >= injector.sent // 2
    injected_ids = {id(m) for m in injected}
    load = worst_second_load_pct([m for m in messages if id(m) not in injected_ids])
    print(f"worst 1 s bus load with the tester (injected frames left out): {load:.2f} %")
    assert load < 30.0
