# hhv-trace's E2E check (CRC-8/SAE-J1850 over data ID + bytes 1..7, alive counter) against the
# catalogue check value and against the firmware's codec (hhv_codec_probe), both directions.
import json
import os
import subprocess
from pathlib import Path

import cantools
import pytest

from hhv_trace import e2e, synth

SOURCE = Path(os.environ.get("HHV_SOURCE_DIR", Path(__file__).resolve().parents[2]))
DBC = SOURCE / "can_dbc" / "hhv.dbc"
PROBE = Path(os.environ.get("HHV_BIN", SOURCE / "build" / "bin")) / "hhv_codec_probe"


def probe(requests):
    if not PROBE.is_file():
        pytest.skip(f"{PROBE} not built; build the default preset")
    r = subprocess.run([str(PROBE)], input="\n".join(json.dumps(q) for q in requests) + "\n",
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    return [json.loads(line) for line in r.stdout.splitlines()]


def test_crc_catalogue_check_value():
    assert e2e.crc8_sae_j1850(b"123456789") == 0x4B
    assert e2e.crc8_sae_j1850(b"") == 0x00  # init 0xFF xor 0xFF


def test_receiver_counts_like_the_firmware():
    rx = e2e.E2eReceiver()
    frames = [e2e.protect(bytes(8), 0x1102, c) for c in (0, 1, 1, 4, 5)]
    assert [rx.check(f, 0x1102) for f in frames] == ["initial", "ok", "repeated", "skipped", "ok"]
    assert (rx.repeated_frames, rx.skip_events, rx.lost_frames) == (1, 1, 2)
    bad = bytes([frames[0][0] ^ 1]) + frames[0][1:]
    assert rx.check(bad, 0x1102) == "crc_mismatch" and rx.crc_errors == 1
    assert rx.check(frames[0][:7], 0x1102) == "wrong_dlc" and rx.dlc_errors == 1
    assert rx.last_counter == 5  # bad frames leave the sequence alone


def test_crc_agrees_with_the_firmware_on_random_bytes():
    import random

    rng = random.Random(6)
    blobs = [bytes(rng.randrange(256) for _ in range(rng.randrange(1, 12))) for _ in range(50)]
    answers = probe([{"op": "crc8", "data": b.hex()} for b in blobs])
    assert [a["crc"] for a in answers] == [e2e.crc8_sae_j1850(b) for b in blobs]


def test_synthesised_frames_pass_the_firmware_check_and_decode():
    db = cantools.database.load_file(str(DBC))
    frames = list(synth.steps(db, 20, synth.constant_run(12.5, 1.5)))
    by_id = {}
    for f in frames:
        by_id.setdefault(f.arbitration_id, []).append(bytes(f.data).hex())
    reqs = [{"op": "check", "data_id": int(db.get_message_by_frame_id(i).dbc.attributes["E2EDataId"].value),
             "frames": hexes} for i, hexes in by_id.items()]
    for ans in probe(reqs):
        statuses = [r["status"] for r in ans["results"]]
        assert statuses[0] == "initial" and set(statuses[1:]) == {"ok"}, statuses
    wheel = next(bytes(f.data) for f in frames if f.arbitration_id == 0x100)
    dec = probe([{"op": "decode", "id": 0x100, "data": wheel.hex()}])[0]
    assert dec["status"] == "ok" and dec["signals"]["VehicleSpeed"] == pytest.approx(12.5)


def test_firmware_encoded_frames_pass_our_check():
    db = cantools.database.load_file(str(DBC))
    reqs = [{"op": "encode", "message": "PLANT_ENGINE",
             "signals": {"EngineSpeed": 2000.0 + 10 * k, "EngineTorque": 100.0, "FuelRate": 1.234,
                         "EngineGear": 3, "EngAliveCounter": k % 16}} for k in range(20)]
    data_id = int(db.get_message_by_name("PLANT_ENGINE").dbc.attributes["E2EDataId"].value)
    rx = e2e.E2eReceiver()
    statuses = [rx.check(bytes.fromhex(a["data"]), data_id) for a in probe(reqs)]
    assert statuses[0] == "initial" and set(statuses[1:]) == {"ok"}, statuses
