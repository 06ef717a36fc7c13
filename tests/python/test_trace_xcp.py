# hhv-trace's XCP DAQ decoder (hhv_trace/xcp_daq.py) on sessions built frame by frame: two DAQ
# lists, values split by the A2L's measurements, refusals, lost answers, and its one-line errors.
import os
import struct
import subprocess
import sys
from pathlib import Path

from hhv_trace.xcp_daq import Measurement, decode_xcp, summarize_xcp

SOURCE = Path(os.environ.get("HHV_SOURCE_DIR", Path(__file__).resolve().parents[2]))
TOOLS_ENV = dict(os.environ, PYTHONPATH=str(SOURCE / "tools"))
CRO, DTO = 0x700, 0x701
BASE = 0x00020000
MEASUREMENTS = [Measurement("command", BASE, "FLOAT32_IEEE"), Measurement("state", BASE + 40, "UBYTE"),
                Measurement("inactive_reason", BASE + 41, "UBYTE"),
                Measurement("command_valid", BASE + 42, "UBYTE"), Measurement("gear", BASE + 43, "UBYTE"),
                Measurement("steps", BASE + 48, "ULONG")]
OK = bytes([0xFF])


def session():
    """Two lists: list 0 = one ODT (steps, the four state bytes as one entry); list 1 = one ODT
    (command, and 2 bytes no measurement covers). A refused write, an unanswered GET_STATUS."""
    f = []
    t = [0.0]

    def cro(*payload, answer=OK):
        t[0] += 0.001
        f.append((t[0], CRO, bytes(payload)))
        if answer is not None:
            f.append((t[0] + 0.0005, DTO, answer))

    def write_daq(size, address, answer=OK):
        cro(0xE1, 0xFF, size, 0, *struct.pack("<I", address), answer=answer)

    cro(0xFF, 0x00, answer=bytes([0xFF, 0x05, 0x80, 8, 8, 0, 1, 1]))
    cro(0xFD, answer=None)                               # lost answer
    cro(0xD6)
    cro(0xD5, 0, 2, 0)                                   # two lists
    cro(0xD4, 0, 0, 0, 1)
    cro(0xD4, 0, 1, 0, 1)
    cro(0xD3, 0, 0, 0, 0, 2)
    cro(0xD3, 0, 1, 0, 0, 2)
    cro(0xE2, 0, 0, 0, 0, 0)
    write_daq(4, BASE + 48)
    write_daq(4, BASE + 40)
    write_daq(4, 0x20000000, answer=bytes([0xFE, 0x24]))  # refused: not a described object
    cro(0xE2, 0, 1, 0, 0, 0)
    write_daq(4, BASE)
    write_daq(2, BASE + 60)
    cro(0xDE, 1, 0, 0, answer=bytes([0xFF, 0]))         # FIRST_PID 0
    cro(0xDE, 1, 1, 0, answer=bytes([0xFF, 1]))         # FIRST_PID 1
    for step in range(5):
        t[0] += 0.01
        f.append((t[0], DTO, bytes([0]) + struct.pack("<I", 100 + step) + bytes([2, 0, 1, step % 6])))
        f.append((t[0], DTO, bytes([1]) + struct.pack("<f", 0.25 * step) + struct.pack("<H", 7)))
    f.append((t[0], DTO, bytes([5, 1, 2, 3])))           # a PID no list has
    f.append((t[0], DTO, bytes([0, 1, 2])))              # shorter than its ODT
    cro(0xFE)                                            # DISCONNECT: the lists are gone
    f.append((t[0] + 0.01, DTO, bytes([0]) + bytes(8)))  # after it: of no started list
    return f


def test_two_lists_decode_into_named_values_and_raw_bytes():
    x = decode_xcp(session(), CRO, DTO, MEASUREMENTS)
    assert x.columns == ["steps", "state", "inactive_reason", "command_valid", "gear", "command",
                         f"0x{BASE + 60:08X}[2]"]
    list0 = [v for _, pid, v in x.samples if pid == 0]
    list1 = [v for _, pid, v in x.samples if pid == 1]
    assert [v["steps"] for v in list0] == [100, 101, 102, 103, 104]
    assert [v["gear"] for v in list0] == [0, 1, 2, 3, 4] and {v["state"] for v in list0} == {2}
    assert [v["command"] for v in list1] == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert {v[f"0x{BASE + 60:08X}[2]"] for v in list1} == {7}
    assert (x.dtos, x.unknown_pid_dtos, x.short_dtos) == (13, 2, 1)
    assert x.refused == {"WRITE_DAQ: ERR_ACCESS_DENIED": 1}
    assert x.unanswered == 1 and x.commands["WRITE_DAQ"] == 5
    s = summarize_xcp(x)
    assert s["daq_odts"]["0"] == [{"address": "0x00020030", "size": 4},
                                  {"address": "0x00020028", "size": 4}]
    assert s["values"]["steps"] == {"samples": 5, "first": 100, "last": 104, "min": 100, "max": 104}


def test_without_an_a2l_each_entry_is_its_address():
    x = decode_xcp(session(), CRO, DTO)
    assert x.columns[:2] == ["0x00020030[4]", "0x00020028[4]"]
    first = x.samples[0][2]
    assert first["0x00020030[4]"] == 100 and first["0x00020028[4]"] == 0x00010002


def hhv_trace(*args):
    return subprocess.run([sys.executable, "-m", "hhv_trace", "--no-progress", *map(str, args)],
                          capture_output=True, text=True, env=TOOLS_ENV, timeout=120)


def write_log(path, frames):
    path.write_text("".join(f"({t:.6f}) can0 {i:03X}#{d.hex().upper()}\n" for t, i, d in frames))
    return path


def test_the_cli_writes_the_csv_and_the_summary_counts(tmp_path):
    log = write_log(tmp_path / "xcp.log", session())
    r = hhv_trace("xcp", log, "-o", tmp_path / "daq.csv")
    assert r.returncode == 0, r.stderr
    rows = (tmp_path / "daq.csv").read_text().splitlines()
    assert rows[0] == "log_time_s,pid,0x00020030[4],0x00020028[4],0x00020000[4],0x0002003C[2]"
    assert len(rows) == 1 + 10
    assert "10 DAQ rows" in r.stderr
    s = hhv_trace("summary", log)
    assert s.returncode == 0, s.stderr
    assert "XCP         18 commands (1 refused), 2 DAQ ODTs, 13 DAQ DTOs (2 of no started list), " \
           "1 commands unanswered" in s.stdout


def test_bad_input_is_one_line(tmp_path):
    plain = write_log(tmp_path / "plain.log", [(0.0, 0x123, bytes(8))])
    r = hhv_trace("xcp", plain)
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0 and "no DAQ to decode (no XCP frames)" in r.stderr
    log = write_log(tmp_path / "xcp.log", session())
    r = hhv_trace("xcp", log, "--a2l", tmp_path / "missing.a2l")
    assert r.returncode == 2 and "no such A2L file" in r.stderr
    bad = tmp_path / "bad.a2l"
    bad.write_text("this is not ASAP2\n")
    r = hhv_trace("xcp", log, "--a2l", bad)
    assert r.returncode == 2 and r.stderr.count("\n") == 1, r.stderr
    assert "bad.a2l" in r.stderr
