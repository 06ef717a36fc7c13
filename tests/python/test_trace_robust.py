# hhv-trace on broken and unreadable traces: unknown IDs, truncated lines, wrong DLC, timestamps
# going back, error frames, bad CRCs and skipped counters are counted; unreadable files exit 2.
import json
import os
import subprocess
import sys
from pathlib import Path

import cantools
import pytest

from hhv_trace import synth

SOURCE = Path(os.environ.get("HHV_SOURCE_DIR", Path(__file__).resolve().parents[2]))
DBC = SOURCE / "can_dbc" / "hhv.dbc"
HHV_TRACE = Path(sys.executable).parent / "hhv-trace"
STEPS = 200


def run(*args, timeout=120):
    return subprocess.run([str(HHV_TRACE), "--dbc", str(DBC), "--no-progress", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)


def summary(log):
    r = run("summary", log, "--json")
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    return json.loads(r.stdout)


@pytest.fixture(scope="module")
def clean_lines(tmp_path_factory):
    db = cantools.database.load_file(str(DBC))
    path = tmp_path_factory.mktemp("clean") / "clean.log"
    synth.write(path, synth.steps(db, STEPS, synth.constant_run(10.0, 2.0)))
    return path.read_text().splitlines()


def flip_crc(line):
    ts, ch, frame, *rest = line.split()
    can_id, data = frame.split("#")
    data = f"{int(data[:2], 16) ^ 0x5A:02X}" + data[2:]
    return " ".join([ts, ch, f"{can_id}#{data}", *rest])


@pytest.fixture(scope="module")
def broken_log(tmp_path_factory, clean_lines):
    lines = list(clean_lines)
    wheel = [i for i, l in enumerate(lines) if " 100#" in l]
    engine = [i for i, l in enumerate(lines) if " 120#" in l]
    lines[wheel[20]] = flip_crc(lines[wheel[20]])            # 1 bad CRC on PLANT_WHEEL
    lines[engine[30]] = flip_crc(lines[engine[30]])          # 1 bad CRC on PLANT_ENGINE
    del lines[engine[50]:engine[50] + 1]                     # PLANT_ENGINE skips one counter value
    extra = [
        "(0.055000) can0 7FF#0102030405060708 R",            # unknown ID
        "(0.056000) can0 18FF0001#0102 R",                   # unknown extended ID
        "(0.05700",                                          # truncated line
        "(0.058000) can0 13",                                # truncated line
        "(0.059000) can0 100#7C00CF R",                      # PLANT_WHEEL with DLC 3
        "(0.001000) can0 7FE#00 R",                          # timestamp going back (unknown ID)
        "(0.060000) can0 20000080#0000000000000000 R",       # error frame (CAN_ERR_FLAG|BUSERROR)
    ]
    lines[40:40] = extra
    path = tmp_path_factory.mktemp("broken") / "broken.log"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_broken_trace_faults_are_counted(broken_log):
    s = summary(broken_log)
    f = s["frames"]
    assert f["unknown_id"] == 3
    assert set(f["unknown_ids"]) == {"0x7FF", "0x7FE", "0x18FF0001"}
    assert f["malformed_lines"] == 2
    assert f["error_frames"] == 1
    assert f["timestamps_backwards"] >= 1
    m = s["messages"]
    assert m["PLANT_WHEEL"]["crc_errors"] == 1
    assert m["PLANT_WHEEL"]["dlc_errors"] == 1
    assert m["PLANT_ENGINE"]["crc_errors"] == 1
    assert m["PLANT_ENGINE"]["counter_errors"] == 2          # after the bad CRC and the deletion
    assert m["PLANT_ENGINE"]["frames_lost_by_counter"] == 2
    assert m["PLANT_ENGINE"]["count"] == STEPS - 1
    assert m["PLANT_SYNC"]["crc_errors"] == m["PLANT_SYNC"]["counter_errors"] == 0
    assert any("line" in p for p in s["problem_examples"])


def test_broken_trace_physics_still_follows_sample_and_hold(broken_log):
    # Dropped frames are bridged by the previous value, so a constant run keeps its totals.
    s = summary(broken_log)
    assert s["distance_m"] == pytest.approx(10.0 * STEPS * 0.01, rel=1e-6)
    assert s["fuel_g"] == pytest.approx(2.0 * STEPS * 0.01, rel=1e-6)


def test_text_report_of_broken_trace_has_no_traceback(broken_log):
    r = run("summary", broken_log)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stdout + r.stderr
    assert "malformed lines" in r.stdout and "unknown ID" in r.stdout


def test_broken_trace_converted_keeps_its_faults(broken_log, tmp_path):
    for suffix in (".asc", ".blf"):
        out = tmp_path / f"broken{suffix}"
        r = run("convert", broken_log, out)
        assert r.returncode == 0, r.stderr
        assert "2 malformed lines" in r.stderr
        s = summary(out)
        assert s["frames"]["unknown_id"] == 3
        assert s["frames"]["error_frames"] == 1
        assert s["messages"]["PLANT_WHEEL"]["crc_errors"] == 1
        assert s["messages"]["PLANT_ENGINE"]["frames_lost_by_counter"] == 2


def test_truncated_blf_is_reported(broken_log, tmp_path):
    blf = tmp_path / "whole.blf"
    assert run("convert", broken_log, blf).returncode == 0
    cut = tmp_path / "cut.blf"
    cut.write_bytes(blf.read_bytes()[: blf.stat().st_size // 2])
    s = summary(cut)
    assert s["frames"]["truncated"] is True
    assert 0 < s["frames"]["data"] < summary(blf)["frames"]["data"]


def one_line_exit_2(r, needle):
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert "Traceback" not in r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert lines[0].startswith("hhv-trace: error:") and needle in lines[0]
    assert r.stdout == ""


@pytest.mark.parametrize("command", ["summary", "plot", "decode"])
def test_missing_file_exits_2_with_one_line(tmp_path, command):
    extra = ["-o", str(tmp_path / "out")] if command == "plot" else []
    one_line_exit_2(run(command, tmp_path / "nope.log", *extra), "no such file")


def test_directory_exits_2(tmp_path):
    d = tmp_path / "dir.log"
    d.mkdir()
    one_line_exit_2(run("summary", d), "is a directory")


@pytest.mark.parametrize("suffix,content", [
    (".log", b"\x00\xff\x13 not a candump line\nneither is this\n"),
    (".blf", b"\x00\xff\x13garbage" * 20),
    (".asc", b"random words\nmore words\n"),
    (".csv", b"x\n1,2\n"),
    (".trc", b"\x89PNG\r\n\x1a\n\x00\x00"),
    (".log", b""),
])
def test_garbage_exits_2_with_one_line(tmp_path, suffix, content):
    p = tmp_path / f"garbage{suffix}"
    p.write_bytes(content)
    r = run("summary", p)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert "Traceback" not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and r.stderr.startswith("hhv-trace: error:")


def test_unknown_extension_exits_2(tmp_path):
    p = tmp_path / "trace.xyz"
    p.write_text("(0.0) can0 100#00\n")
    one_line_exit_2(run("summary", p), "unknown log format")


def test_convert_to_unknown_format_exits_2(broken_log, tmp_path):
    one_line_exit_2(run("convert", broken_log, tmp_path / "out.xyz"), "cannot write")


def test_missing_dbc_exits_2(broken_log, tmp_path):
    r = subprocess.run([str(HHV_TRACE), "--dbc", str(tmp_path / "none.dbc"), "summary", str(broken_log)],
                       capture_output=True, text=True, timeout=60)
    one_line_exit_2(r, "DBC")


def test_usage_error_exits_2():
    r = subprocess.run([str(HHV_TRACE), "frobnicate"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "Traceback" not in r.stderr


def test_trace_with_only_some_messages_reports_what_is_missing(tmp_path):
    db = cantools.database.load_file(str(DBC))
    wheel = db.get_message_by_name("PLANT_WHEEL")
    log = tmp_path / "wheel_only.asc"
    import can

    synth.write(log, (can.Message(timestamp=50.0 + 0.01 * k, arbitration_id=wheel.frame_id,
                                  is_extended_id=False, data=synth.encode(wheel, {"VehicleSpeed": 3.0}, k))
                      for k in range(100)))
    s = summary(log)
    assert s["time_base"] == "log timestamps"
    assert s["distance_m"] == pytest.approx(3.0 * 1.0, rel=1e-6)  # 100 frames x 10 ms hold
    assert s["fuel_g"] is None and s["fuel_economy_mpg"] is None and s["cvt_active_share"] is None
    assert "PLANT_ENGINE.FuelRate" in s["missing_signals"]
    r = run("summary", log)
    assert r.returncode == 0 and "n/a" in r.stdout and "Traceback" not in r.stderr


def test_standstill_and_fuel_free_runs_do_not_divide_by_zero(tmp_path):
    db = cantools.database.load_file(str(DBC))
    stand, coast = tmp_path / "stand.log", tmp_path / "coast.log"
    synth.write(stand, synth.steps(db, 100, synth.constant_run(0.0, 0.8, alpha_hat_m=0.0, state=1)))
    synth.write(coast, synth.steps(db, 100, synth.constant_run(5.0, 0.0)))
    s = summary(stand)
    assert s["distance_m"] == 0.0 and s["fuel_economy_mpg"] == 0.0 and s["cvt_active_share"] == 0.0
    s = summary(coast)
    assert s["fuel_g"] == 0.0 and s["fuel_economy_mpg"] is None
    for log in (stand, coast):
        r = run("summary", log)
        assert r.returncode == 0 and "Traceback" not in r.stderr


def test_only_error_frames_is_a_trace_not_an_error(tmp_path):
    import can

    log = tmp_path / "errors.log"
    synth.write(log, (can.Message(timestamp=0.01 * k, is_error_frame=True) for k in range(5)))
    s = summary(log)
    assert s["frames"]["error_frames"] == 5 and s["frames"]["data"] == 0
    assert s["duration_s"] == pytest.approx(0.04)
