"""SIGTERM stops `hhv run` in either of its two runs — the closed loop and the baseline (the
conventional vehicle run after it) — after the current step: exit 128 + 15, the summary without
the baseline, one stderr line saying where it stopped. A 1e5 s synthetic cycle makes the runs
long; the signal is sent when the run's progress line (stderr on a pseudo-terminal) appears."""
import json
import os
import pty
import select
import signal
import subprocess
from pathlib import Path

import pytest

SOURCE = Path(os.environ.get("HHV_SOURCE_DIR", Path(__file__).resolve().parents[2]))
HHV = Path(os.environ.get("HHV_BIN", SOURCE / "build" / "bin")) / "hhv"
DURATION_S = 100000  # the loader's cap is 1e6 s
HANG_GUARD_S = 600   # only against a hang: the assertions are on what the process reports


@pytest.fixture(scope="module")
def long_cycle(tmp_path_factory):
    """An EPA-format schedule of DURATION_S seconds: 100 s trips (ramp to 30 mph, cruise, stop)."""
    lines = ["synthetic long cycle", "seconds\tmph"]
    for t in range(DURATION_S + 1):
        s = t % 100
        mph = min(s, 30) if s < 60 else max(0, 30 - 2 * (s - 60))
        lines.append(f"{t}\t{mph}")
    path = tmp_path_factory.mktemp("cycle") / "long.txt"
    path.write_text("\n".join(lines) + "\n")
    return path


def stop_when(marker, args):
    """Runs hhv with stderr on a pseudo-terminal (so it draws its progress line), sends SIGTERM
    once `marker` shows on it, and returns (exit status, stdout, stderr text)."""
    if not HHV.is_file():
        pytest.fail(f"{HHV} is not built: run 'cmake --build --preset default'")
    master, slave = pty.openpty()
    proc = subprocess.Popen([str(HHV), *map(str, args)], stdout=subprocess.PIPE, stderr=slave,
                            stdin=subprocess.DEVNULL, text=True)
    os.close(slave)
    seen = b""
    signalled = False
    try:
        while True:
            ready, _, _ = select.select([master], [], [], HANG_GUARD_S)
            assert ready, f"no output for {HANG_GUARD_S} s; stderr so far: {seen!r}"
            try:
                chunk = os.read(master, 4096)
            except OSError:  # EIO: the process closed its end
                break
            if not chunk:
                break
            seen += chunk
            if not signalled and marker.encode() in seen:
                proc.send_signal(signal.SIGTERM)
                signalled = True
        out, _ = proc.communicate(timeout=HANG_GUARD_S)
    finally:
        if proc.poll() is None:
            proc.kill()
        os.close(master)
    assert signalled, f"{marker!r} never appeared on stderr: {seen!r}"
    return proc.returncode, out, seen.decode(errors="replace")


def notices(stderr):
    """The stderr lines other than the progress line's redraws."""
    text = stderr.replace("\x1b[K", "").replace("\r", "\n")
    return [l for l in text.splitlines() if l.strip() and not l.startswith(("hhv lockstep",
                                                                            "hhv baseline"))]


def stopped_run(marker, long_cycle):
    """`hhv run --json` on the long cycle, controller off, stopped when `marker` shows: checks
    what every stop reports (exit 128 + SIGTERM, interrupted, no baseline, one stderr line) and
    returns the JSON result and that line."""
    status, out, err = stop_when(marker, ["run", "--cycle", long_cycle, "--controller", "off",
                                          "--json"])
    assert status == 128 + signal.SIGTERM, err
    result = json.loads(out)
    assert result["interrupted"] is True
    assert result["baseline"] is None and result["improvement_pct"] is None
    lines = notices(err)
    assert len(lines) == 1, lines
    assert lines[0].startswith("hhv: stopped by SIGTERM at t = "), lines[0]
    return result, lines[0]


def test_sigterm_during_the_baseline_stops_it(long_cycle):
    result, line = stopped_run("hhv baseline", long_cycle)
    assert result["steps"] == DURATION_S * 100  # the closed loop itself ran to the end
    assert "of the baseline run" in line
    stopped_at_s = float(line.split("t = ")[1].split(" s")[0])
    assert stopped_at_s < DURATION_S  # before the end of the cycle, not after it


def test_sigterm_during_the_closed_loop_stops_it_and_runs_no_baseline(long_cycle):
    result, line = stopped_run("hhv lockstep", long_cycle)
    assert 0 < result["steps"] < DURATION_S * 100
    assert "baseline run" not in line


def test_the_text_summary_of_a_stopped_run_says_interrupted(long_cycle):
    status, out, err = stop_when("hhv lockstep", ["run", "--cycle", long_cycle,
                                                  "--controller", "off"])
    assert status == 128 + signal.SIGTERM, err
    first = out.splitlines()[0]
    assert first.startswith("hhv run: ") and first.endswith("INTERRUPTED"), first
    assert "improvement" not in out
