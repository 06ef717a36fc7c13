# hhv-trace fed hostile logs: random bytes, truncated candump lines, random valid-looking frames,
# truncated .blf/.asc/.gz. Each run ends with status 0 (problems counted) or 2 (one line), never a traceback.
import json
import os
import random
import subprocess
import sys
from pathlib import Path

import can
import pytest

from hhv_trace import synth
from hhv_trace.paths import default_dbc, load_dbc

TIMEOUT_S = 120
SEEDS = range(3)


def run_trace(*args, cwd=None):
    """Runs hhv-trace as a user would (python -m hhv_trace); returns the CompletedProcess."""
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.run([sys.executable, "-m", "hhv_trace", "--no-progress", *map(str, args)],
                          capture_output=True, text=True, timeout=TIMEOUT_S, env=env, cwd=cwd)


def assert_clean_outcome(p, what):
    """Exit 0, or exit 2 with exactly one 'hhv-trace: error:' line; never a traceback."""
    assert "Traceback" not in p.stderr, f"{what}: traceback\n{p.stderr[-2000:]}"
    assert p.returncode in (0, 2), f"{what}: exit {p.returncode}\n{p.stderr[-2000:]}"
    if p.returncode == 2:
        lines = [l for l in p.stderr.splitlines() if l.strip()]
        assert len(lines) == 1, f"{what}: expected one line on stderr, got {lines!r}"
        assert lines[0].startswith("hhv-trace: error: "), f"{what}: {lines[0]!r}"


def good_messages(n_steps=40):
    db = load_dbc(default_dbc())
    return list(synth.steps(db, n_steps, synth.constant_run(10.0, 1.5)))


def write_candump(path, messages):
    synth.write(path, messages)
    return path


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("suffix", [".log", ".asc", ".blf", ".csv", ".trc", ".log.gz"])
def test_random_bytes(tmp_path, seed, suffix):
    rng = random.Random(seed)
    f = tmp_path / f"garbage{suffix}"
    f.write_bytes(bytes(rng.randrange(256) for _ in range(rng.randrange(1, 4096))))
    for sub in (["summary", "--json"], ["decode"]):
        p = run_trace(*sub, f)
        assert_clean_outcome(p, f"{sub[0]} {f.name}")


@pytest.mark.parametrize("seed", SEEDS)
def test_truncated_and_mangled_candump_lines(tmp_path, seed):
    rng = random.Random(seed)
    src = write_candump(tmp_path / "good.log", good_messages())
    lines = src.read_text().splitlines()
    broken = []
    mangled = 0
    for line in lines:
        r = rng.random()
        if r < 0.1:
            broken.append(line[: rng.randrange(len(line))])  # cut anywhere
            mangled += 1
        elif r < 0.15:
            i = rng.randrange(len(line))
            broken.append(line[:i] + chr(rng.randrange(32, 127)) + line[i + 1:])  # one char changed
            mangled += 1
        else:
            broken.append(line)
    f = tmp_path / "mangled.log"
    f.write_text("\n".join(broken) + "\n")
    p = run_trace("summary", "--json", f)
    assert_clean_outcome(p, "summary of a mangled candump log")
    if p.returncode == 0:
        s = json.loads(p.stdout)
        fr = s["frames"]
        # Every frame is either read (and then maybe an E2E/ID error) or counted as malformed.
        counted = (fr["malformed_lines"] + fr["crc_errors"] + fr["dlc_errors"] + fr["counter_errors"]
                   + fr["unknown_id"] + fr["reader_warnings"])
        assert fr["data"] <= len(lines)
        if mangled:
            assert counted > 0 or fr["data"] < len(lines), "mangled lines went uncounted"


def test_a_cut_last_line_is_counted(tmp_path):
    src = write_candump(tmp_path / "good.log", good_messages(5))
    text = src.read_text()
    f = tmp_path / "cut.log"
    f.write_text(text[: len(text) - 9])  # the last frame loses its tail and its newline
    p = run_trace("summary", "--json", f)
    assert_clean_outcome(p, "summary of a log cut mid-line")
    assert p.returncode == 0
    s = json.loads(p.stdout)
    n = len(text.splitlines())
    fr = s["frames"]
    assert fr["data"] == n - 1 or fr["malformed_lines"] + fr["crc_errors"] + fr["dlc_errors"] >= 1


@pytest.mark.parametrize("seed", SEEDS)
def test_random_valid_looking_frames(tmp_path, seed):
    """Well-formed candump lines with random IDs, DLCs and payloads: all read, errors counted."""
    rng = random.Random(seed)
    db = load_dbc(default_dbc())
    ids = [m.frame_id for m in db.messages] + [0x7FF, 0x000, 0x123]
    msgs = []
    t = 1000.0
    for i in range(400):
        t += rng.choice([0.0003, 0.001, 0.01, -0.002])  # sometimes backwards
        dlc = rng.choice([8, 8, 8, 0, 1, 7])
        msgs.append(can.Message(timestamp=t, arbitration_id=rng.choice(ids), is_extended_id=False,
                                dlc=dlc, data=bytes(rng.randrange(256) for _ in range(dlc)),
                                channel=0))
    f = write_candump(tmp_path / "random.log", msgs)
    p = run_trace("summary", "--json", f)
    assert_clean_outcome(p, "summary of random frames")
    assert p.returncode == 0
    fr = json.loads(p.stdout)["frames"]
    assert fr["data"] == len(msgs)
    assert fr["malformed_lines"] == 0
    # Random payloads nearly never carry a good CRC; DLC 0/1/7 frames of a DBC ID are DLC errors.
    assert fr["crc_errors"] + fr["dlc_errors"] + fr["unknown_id"] > len(msgs) // 2
    p = run_trace("decode", f, "-o", tmp_path / "random.csv")
    assert_clean_outcome(p, "decode of random frames")


@pytest.mark.parametrize("suffix", [".blf", ".asc", ".log.gz", ".csv"])
@pytest.mark.parametrize("keep", [0.0, 0.3, 0.97])
def test_truncated_binary_and_text_logs(tmp_path, suffix, keep):
    src = tmp_path / f"good{suffix}"
    synth.write(src, good_messages(60))
    data = src.read_bytes()
    f = tmp_path / f"cut{suffix}"
    f.write_bytes(data[: int(len(data) * keep)])
    for sub in (["summary", "--json"], ["decode"], ["convert"]):
        args = [*sub, f] + ([tmp_path / "out.log"] if sub[0] == "convert" else [])
        p = run_trace(*args)
        assert_clean_outcome(p, f"{sub[0]} of {f.name} cut to {keep:.0%}")
        if sub[0] == "summary" and p.returncode == 0 and keep < 0.97:
            fr = json.loads(p.stdout)["frames"]
            assert fr["data"] < 60 * 7, "a truncated log cannot hold every frame"


def test_a_truncated_blf_is_reported_as_truncated(tmp_path):
    src = tmp_path / "good.blf"
    synth.write(src, good_messages(200))
    data = src.read_bytes()
    f = tmp_path / "cut.blf"
    f.write_bytes(data[: len(data) // 2])
    p = run_trace("summary", "--json", f)
    assert_clean_outcome(p, "summary of a half .blf")
    if p.returncode == 0:
        fr = json.loads(p.stdout)["frames"]
        assert fr["truncated"] is True
        assert fr["data"] < 200 * 7


@pytest.mark.parametrize("target", ["directory", "missing", "empty"])
def test_not_a_log(tmp_path, target):
    f = {"directory": tmp_path, "missing": tmp_path / "nope.log",
         "empty": tmp_path / "empty.log"}[target]
    if target == "empty":
        f.write_bytes(b"")
    p = run_trace("summary", f)
    assert_clean_outcome(p, f"summary of {target}")
    assert p.returncode == 2
