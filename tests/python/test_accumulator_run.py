"""`hhv run --accumulator`: PLANT_ACCUM frames are on the bus only in the accumulator mode, each one
decodes with cantools against can_dbc/hhv.dbc with a valid E2E CRC and advancing counter, and the
JSON result carries the accumulator's figures within its pressure limits (docs/accumulator.md)."""
import json
import os
import subprocess
from pathlib import Path

import can
import cantools
import pytest

SOURCE = Path(os.environ.get("HHV_SOURCE_DIR", Path(__file__).resolve().parents[2]))
HHV = Path(os.environ.get("HHV_BIN", SOURCE / "build" / "bin")) / "hhv"
DBC = SOURCE / "can_dbc" / "hhv.dbc"


def crc8(data):
    """CRC-8/SAE-J1850: poly 0x1D, init 0xFF, xorout 0xFF."""
    crc = 0xFF
    for byte in data:
        crc ^= byte
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


def run(tmp_path, *extra):
    if not HHV.is_file():
        pytest.fail(f"{HHV} is not built: run 'cmake --build --preset default'")
    trace = tmp_path / "trace.log"
    r = subprocess.run([str(HHV), "run", "--cycle", "ECE15", "--no-progress", "--json",
                        "--trace", str(trace), *extra], capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout), list(can.LogReader(str(trace)))


def test_default_run_sends_no_plant_accum_and_has_no_accumulator_result(tmp_path):
    result, frames = run(tmp_path)
    assert "accumulator" not in result
    assert not any(m.arbitration_id == 0x140 for m in frames)


def test_accumulator_frames_decode_with_cantools(tmp_path):
    db = cantools.database.load_file(str(DBC))
    accum = db.get_message_by_name("PLANT_ACCUM")
    result, frames = run(tmp_path, "--accumulator")
    ours = [m for m in frames if m.arbitration_id == 0x140]
    syncs = [m for m in frames if m.arbitration_id == 0x080]
    assert len(ours) == len(syncs) == result["steps"]
    data_id = 0x1106
    previous = None
    socs = []
    for m in ours:
        values = accum.decode(bytes(m.data))
        assert values["AccumCrc"] == crc8(bytes([data_id & 0xFF, data_id >> 8]) + bytes(m.data[1:]))
        if previous is not None:
            assert values["AccumAliveCounter"] == (previous + 1) % 16
        previous = values["AccumAliveCounter"]
        assert 120.0 - 0.05 <= values["AccumPressure"] <= 350.0 + 0.05
        assert 0.0 <= values["AccumSoc"] <= 1.0
        assert values["BrakeTorqueDemand"] >= 0.0
        socs.append(values["AccumSoc"])
    assert max(socs) > min(socs), "the accumulator never moved"
    a = result["accumulator"]
    assert 120.0 <= a["pressure_min_bar"] <= a["pressure_max_bar"] <= 350.0
    assert a["regen_J"] > 0.0
    assert result["closure_error_pct"] < 0.5
    assert a["corrected_fuel_g"] > 0.0
    # The frame order of a step: sensor frames, PLANT_ACCUM, then PLANT_SYNC last.
    ids = [m.arbitration_id for m in frames if m.arbitration_id in (0x100, 0x140, 0x080)][:3]
    assert ids == [0x100, 0x140, 0x080]


def test_bad_accumulator_flag_value_is_one_line(tmp_path):
    r = subprocess.run([str(HHV), "run", "--accumulator=maybe", "--no-progress"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode != 0
    assert "Traceback" not in r.stderr and "terminate called" not in r.stderr
