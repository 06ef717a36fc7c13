"""Hostile command-line and file input for every executable: huge numbers, NaN and infinities in
cycle files, bad timestamps, empty files, directories, FIFOs, binary garbage, too-long interface
names, unknown options, out-of-range values. Each must give exactly one clear line on stderr and
a non-zero exit status — no traceback, no sanitizer report, no core dump, no hang."""
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

BIN = Path(os.environ.get("HHV_BIN", "build/bin"))
HHV = BIN / "hhv"
TIMEOUT_S = 60


def run(cmd, stdin=None, timeout=TIMEOUT_S):
    """Runs `cmd` (a list) with a timeout; a hang fails the test with the command line."""
    try:
        return subprocess.run([str(c) for c in cmd], capture_output=True, text=True,
                              errors="replace", input=stdin, timeout=timeout)
    except subprocess.TimeoutExpired:
        pytest.fail(f"hang: {' '.join(map(str, cmd))} did not finish in {timeout} s")


def assert_one_line_failure(p, prefix, statuses=(1, 2)):
    """Non-zero exit by the program's own choice (not a signal), exactly one stderr line."""
    assert p.returncode >= 0, f"killed by signal {signal.Signals(-p.returncode).name}: {p.stderr[-2000:]}"
    assert p.returncode in statuses, f"exit {p.returncode}, want one of {statuses}: {p.stderr[-2000:]}"
    lines = [l for l in p.stderr.splitlines() if l.strip()]
    assert len(lines) == 1, f"expected one line on stderr, got {len(lines)}: {p.stderr[-2000:]!r}"
    assert lines[0].startswith(prefix), lines[0]
    for bad in ("Traceback", "terminate called", "Sanitizer", "runtime error", "Aborted"):
        assert bad not in p.stderr
    return lines[0]


def subcommands():
    if not HHV.exists():
        return set()
    return {s for s in ("reference", "run", "plant", "ecu")
            if run([HHV, s, "--help"]).returncode == 0}


SUBS = subcommands()


def need(sub):
    if not HHV.exists():
        pytest.skip(f"{HHV} not built")
    if sub not in SUBS:
        pytest.skip(f"'hhv {sub}' does not exist in this build")


# --- cycle files --------------------------------------------------------------------------------

HEADER = "TITLE\tsome cycle\nTest Time, secs\tTarget Speed, mph\n"
BAD_CYCLES = {
    "huge_time": HEADER + "0\t0\n1e400\t3\n",
    "huge_speed": HEADER + "0\t0\n1\t1e308\n",
    "nan_speed": HEADER + "0\t0\n1\tnan\n",
    "NaN_time": HEADER + "0\t0\nNaN\t1\n",
    "inf_speed": HEADER + "0\t0\n1\tinf\n",
    "minus_inf_time": HEADER + "0\t0\n-inf\t1\n",
    "infinity_word": HEADER + "0\t0\n1\tInfinity\n",
    "negative_time": HEADER + "-1\t0\n0\t1\n",
    "repeated_time": HEADER + "0\t0\n1\t2\n1\t3\n",
    "time_backwards": HEADER + "0\t0\n2\t2\n1\t3\n",
    "negative_speed": HEADER + "0\t0\n1\t-3\n",
    "speed_above_200_mph": HEADER + "0\t0\n1\t250\n",
    "empty": "",
    "header_only": HEADER,
    "one_sample": HEADER + "0\t0\n",
    "missing_column": HEADER + "0\t0\n1\n",
    "third_column": HEADER + "0\t0\n1\t2\t3\n",
    "words": HEADER + "zero\tzero\none\ttwo\n",
    "hex_junk": HEADER + "0\t0\n1\t0x\n",
    "comma_decimal": HEADER + "0\t0\n1\t2,5\n",
    "nul_byte": HEADER + "0\t0\n1\t1\x007\n",
    "escape_codes": HEADER + "0\t0\n1\t\x1b[2J\x1b[31mred\n",
    "long_line": HEADER + "0\t0\n1\t" + "9" * 200000 + "x\n",
    "denormal_time_step": HEADER + "0\t0\n5e-324\t1\n",
}

# Valid for the quasi-static reference (one evaluation per sample) but far too long for the
# dynamic plant's 10 ms steps: `hhv run` must refuse them at once, not run for days.
TOO_LONG_CYCLES = {
    "billion_seconds": HEADER + "0\t0\n1e9\t30\n",
    "max_double_seconds": HEADER + "0\t0\n1e308\t30\n",
}


@pytest.mark.parametrize("name", sorted(TOO_LONG_CYCLES))
def test_cycle_too_long_for_the_dynamic_plant(tmp_path, name):
    need("run")
    f = tmp_path / f"{name}.txt"
    f.write_text(TOO_LONG_CYCLES[name])
    line = assert_one_line_failure(run([HHV, "run", "--no-progress", "--cycle", f], timeout=30),
                                   "hhv: error: ", statuses=(2,))
    assert str(f) in line


def binary_garbage(seed, n=4096):
    import random
    rng = random.Random(seed)
    return bytes(rng.randrange(256) for _ in range(n))


def cycle_commands(path):
    """Every command that takes --cycle, with arguments that reach the loader."""
    cmds = []
    if "reference" in SUBS:
        cmds.append([HHV, "reference", "--cycle", path])
    if "run" in SUBS:
        cmds.append([HHV, "run", "--cycle", path, "--no-progress"])
    return cmds


@pytest.mark.parametrize("name", sorted(BAD_CYCLES))
def test_bad_cycle_file(tmp_path, name):
    need("reference")
    f = tmp_path / f"{name}.txt"
    f.write_bytes(BAD_CYCLES[name].encode("utf-8", "surrogatepass"))
    for cmd in cycle_commands(f):
        line = assert_one_line_failure(run(cmd), "hhv: error: ", statuses=(2,))
        assert str(f) in line, f"the error line must name the file: {line}"
        assert len(line) < 400, "the error line quotes too much"


@pytest.mark.parametrize("seed", range(4))
def test_binary_garbage_cycle_file(tmp_path, seed):
    need("reference")
    f = tmp_path / "garbage.bin"
    f.write_bytes(binary_garbage(seed))
    for cmd in cycle_commands(f):
        line = assert_one_line_failure(run(cmd), "hhv: error: ", statuses=(2,))
        assert line.isprintable()


@pytest.mark.parametrize("kind", ["directory", "missing", "fifo", "device", "unreadable"])
def test_cycle_that_is_not_a_readable_file(tmp_path, kind):
    need("reference")
    if kind == "directory":
        f = tmp_path
    elif kind == "missing":
        f = tmp_path / "nope.txt"
    elif kind == "fifo":
        f = tmp_path / "cycle.fifo"
        os.mkfifo(f)
    elif kind == "device":
        f = Path("/dev/zero")
    else:
        if os.geteuid() == 0:
            pytest.skip("root reads every file")
        f = tmp_path / "locked.txt"
        f.write_text(HEADER + "0\t0\n1\t1\n")
        f.chmod(0)
    for cmd in cycle_commands(f):
        assert_one_line_failure(run(cmd, timeout=20), "hhv: error: ", statuses=(2,))


# --- options ------------------------------------------------------------------------------------

def test_no_subcommand_and_unknown_subcommand():
    need("reference")
    assert_one_line_failure(run([HHV]), "hhv: error: ", statuses=(2,))
    assert_one_line_failure(run([HHV, "frobnicate"]), "hhv: error: ", statuses=(2,))


REFERENCE_BAD_OPTIONS = {
    "unknown_option": ["--frobnicate"],
    "unknown_algorithm": ["--algorithm", "fastest"],
    "unknown_psi": ["--psi", "maybe"],
    "points_zero": ["--profile", "10,1", "--points", "0"],
    "points_huge": ["--profile", "10,1", "--points", "1000000000000"],
    "points_nan": ["--profile", "10,1", "--points", "nan"],
    "points_word": ["--profile", "10,1", "--points", "many"],
    "profile_one_value": ["--profile", "10"],
    "profile_word": ["--profile", "fast,1"],
    "profile_nan_speed": ["--profile", "nan,1"],
    "profile_inf_accel": ["--profile", "10,inf"],
    "profile_huge_speed": ["--profile", "1e308,1"],
    "profile_negative_speed": ["--profile", "-5,1"],
    "missing_value": ["--cycle"],
    "builtin_typo": ["--cycle", "ECE16"],
}


@pytest.mark.parametrize("name", sorted(REFERENCE_BAD_OPTIONS))
def test_reference_bad_option(name):
    need("reference")
    assert_one_line_failure(run([HHV, "reference", *REFERENCE_BAD_OPTIONS[name]]), "hhv: error: ",
                            statuses=(2,))


@pytest.mark.parametrize("where", ["directory", "missing_folder"])
def test_reference_samples_cannot_be_written(tmp_path, where):
    need("reference")
    out = tmp_path if where == "directory" else tmp_path / "no" / "such" / "dir" / "s.csv"
    assert_one_line_failure(run([HHV, "reference", "--samples", out]), "hhv: error: ", statuses=(1, 2))


LONG_BUS = "vcan" + "0" * 16  # 20 characters: Linux allows 15 (IFNAMSIZ - 1)


def bus_commands():
    cmds = []
    if "run" in SUBS:
        cmds.append(["run", "--no-progress"])
    if "plant" in SUBS:
        cmds.append(["plant", "--no-progress"])
    if "ecu" in SUBS:
        cmds.append(["ecu"])
    return cmds


@pytest.mark.parametrize("bus", [LONG_BUS, "", "nosuchcan0", "vcan\n0", "../../etc/passwd"])
def test_bus_names(bus):
    cmds = bus_commands()
    if not cmds:
        pytest.skip("no subcommand with --bus in this build")
    for cmd in cmds:
        line = assert_one_line_failure(run([HHV, cmd[0], "--bus", bus, *cmd[1:]], timeout=30),
                                       "hhv: error: ")
        if bus == LONG_BUS:
            assert "15" in line or "IFNAMSIZ" in line or "too long" in line, line


RUN_BAD_OPTIONS = {
    "unknown_option": ["--frobnicate"],
    "unknown_mode": ["--mode", "warp"],
    "unknown_controller": ["--controller", "magic"],
    "ecu_timeout_zero": ["--ecu-timeout-ms", "0"],
    "ecu_timeout_negative": ["--ecu-timeout-ms", "-5"],
    "ecu_timeout_nan": ["--ecu-timeout-ms", "nan"],
    "ecu_timeout_inf": ["--ecu-timeout-ms", "inf"],
    "ecu_timeout_huge": ["--ecu-timeout-ms", "1e400"],
    "ecu_timeout_word": ["--ecu-timeout-ms", "soon"],
}


@pytest.mark.parametrize("name", sorted(RUN_BAD_OPTIONS))
def test_run_bad_option(name):
    need("run")
    assert_one_line_failure(run([HHV, "run", "--no-progress", *RUN_BAD_OPTIONS[name]]),
                            "hhv: error: ", statuses=(2,))


@pytest.mark.parametrize("option", ["--trace", "--csv"])
@pytest.mark.parametrize("where", ["directory", "missing_folder"])
def test_run_outputs_that_cannot_be_written(tmp_path, option, where):
    need("run")
    out = tmp_path if where == "directory" else tmp_path / "no" / "such" / "x.log"
    assert_one_line_failure(run([HHV, "run", "--no-progress", option, out]), "hhv: error: ")


@pytest.mark.parametrize("sub,args", [
    ("plant", ["--bus", "vcan0", "--wait-ecu-s", "-1"]),
    ("plant", ["--bus", "vcan0", "--wait-ecu-s", "nan"]),
    ("plant", ["--bus", "vcan0", "--ecu-timeout-ms", "inf"]),
    ("plant", ["--bus", "vcan0", "--mode", "warp"]),
    ("plant", []),  # --bus is required
    ("ecu", ["--bus", "vcan0", "--idle-timeout-s", "0"]),
    ("ecu", ["--bus", "vcan0", "--idle-timeout-s", "nan"]),
    ("ecu", ["--bus", "vcan0", "--controller", "off"]),
    ("ecu", []),
])
def test_bus_node_bad_option(sub, args):
    need(sub)
    assert_one_line_failure(run([HHV, sub, *args], timeout=30), "hhv: error: ", statuses=(2,))


# --- the other executables ----------------------------------------------------------------------

@pytest.mark.parametrize("seed", range(3))
def test_codec_probe_garbage_stdin(seed):
    exe = BIN / "hhv_codec_probe"
    if not exe.exists():
        pytest.skip(f"{exe} not built")
    garbage = binary_garbage(seed, 300).decode("latin-1")
    for stdin in (garbage, '{"op": "decode"', '{"op": "decode", "id": 1e999}\n', "[]\n"):
        assert_one_line_failure(run([exe], stdin=stdin), "hhv_codec_probe: ", statuses=(1, 2))


@pytest.mark.parametrize("kind", ["garbage", "directory", "missing", "empty"])
def test_vector_runner_bad_vector_file(tmp_path, kind):
    exe = BIN / "hhv_vector_runner"
    if not exe.exists():
        pytest.skip(f"{exe} not built")
    f = {"garbage": tmp_path / "g.vec", "directory": tmp_path, "missing": tmp_path / "no.vec",
         "empty": tmp_path / "empty.vec"}[kind]
    if kind == "garbage":
        f.write_bytes(binary_garbage(7, 2048))
    if kind == "empty":
        f.write_bytes(b"")
    p = run([exe, f])
    if kind == "empty" and p.returncode == 0:
        return  # an empty vector is a valid, empty run
    assert_one_line_failure(p, "hhv_vector_runner: ", statuses=(1, 2, 3))

def test_hhv_trace_bad_input(tmp_path):
    base = [sys.executable, "-m", "hhv_trace", "--no-progress"]
    assert_one_line_failure(run(base + ["summary", tmp_path / "nope.log"]), "hhv-trace: error: ",
                            statuses=(2,))
    assert_one_line_failure(run(base + ["frobnicate"]), "hhv-trace: error: ", statuses=(2,))
    assert_one_line_failure(run(base + ["--dbc", tmp_path / "no.dbc", "summary", tmp_path]),
                            "hhv-trace: error: ", statuses=(2,))
    garbage_dbc = tmp_path / "garbage.dbc"
    garbage_dbc.write_bytes(binary_garbage(1, 512))
    log = tmp_path / "x.log"
    log.write_text("(0.000000) vcan0 080#0000000000000000\n")
    assert_one_line_failure(run(base + ["--dbc", garbage_dbc, "summary", log]), "hhv-trace: error: ",
                            statuses=(2,))
