# `--rt-priority`, `--lock-memory` and `--cpu` of the real-time mode: applied and reported in the
# JSON with the wake-up latency distribution, refused with one line when not permitted.
import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

SOURCE = Path(os.environ.get("HHV_SOURCE_DIR", Path(__file__).resolve().parents[2]))
HHV = Path(os.environ.get("HHV_BIN", SOURCE / "build" / "bin")) / "hhv"


@pytest.fixture(scope="module")
def short_cycle(tmp_path_factory):
    path = tmp_path_factory.mktemp("cycle") / "three.txt"
    path.write_text("three seconds\nseconds\tmph\n0\t0\n1\t4\n2\t8\n3\t8\n")
    return path


def hhv(*args, user=None, timeout=120):
    if not HHV.is_file():
        pytest.skip(f"{HHV} not built; build the default preset")
    cmd = [str(HHV), *map(str, args)]
    if user is not None:  # that user, with no locked memory allowed (its limit may be 8 MiB)
        cmd = ["prlimit", "--memlock=0:0", "setpriv", "--reuid", str(user), "--regid", str(user),
               "--clear-groups"] + cmd
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def one_line(err):
    lines = [l for l in err.splitlines() if l.strip()]
    assert len(lines) == 1, err
    return lines[0]


@pytest.mark.parametrize("option", [["--rt-priority", "10"], ["--lock-memory"], ["--cpu", "0"]])
def test_the_options_need_the_real_time_mode(short_cycle, option):
    r = hhv("run", "--cycle", short_cycle, "--no-baseline", "--no-progress", *option)
    assert r.returncode == 2
    assert "add --mode realtime" in one_line(r.stderr)


def test_a_cpu_that_is_not_there_is_one_line(short_cycle):
    r = hhv("run", "--mode", "realtime", "--cycle", short_cycle, "--no-baseline", "--no-progress",
            "--cpu", os.cpu_count() + 3)
    assert r.returncode == 1
    assert f"--cpu {os.cpu_count() + 3}: this machine has CPUs 0..{os.cpu_count() - 1}" in one_line(r.stderr)


@pytest.mark.skipif(os.geteuid() != 0 or not (shutil.which("setpriv") and shutil.which("prlimit")),
                    reason="needs root to drop to an unprivileged user (setpriv, prlimit)")
@pytest.mark.parametrize("option,needs", [(["--rt-priority", "10"], "CAP_SYS_NICE"),
                                          (["--lock-memory"], "CAP_IPC_LOCK")])
def test_an_unprivileged_user_is_refused_with_one_line(short_cycle, option, needs):
    if option == ["--lock-memory"] and b"libasan" in HHV.read_bytes():
        pytest.skip("AddressSanitizer's runtime intercepts mlockall and makes it succeed")
    cycle = Path("/tmp") / f"hhv-rt-{os.getpid()}.txt"  # readable by the user
    shutil.copy(short_cycle, cycle)
    cycle.chmod(0o644)
    try:
        r = hhv("run", "--mode", "realtime", "--cycle", cycle, "--no-baseline", "--no-progress",
                *option, user=65534)
    finally:
        cycle.unlink()
    assert r.returncode == 1, r.stderr
    line = one_line(r.stderr)
    assert option[0] in line and needs in line, line


@pytest.mark.skipif(os.geteuid() != 0, reason="SCHED_FIFO and mlockall need root here")
def test_a_real_time_run_reports_its_set_up_and_latency_distribution(short_cycle):
    r = hhv("run", "--mode", "realtime", "--cycle", short_cycle, "--no-baseline", "--no-progress",
            "--json", "--rt-priority", "10", "--lock-memory", "--cpu", "0")
    assert r.returncode == 0, r.stderr
    j = json.loads(r.stdout)
    assert j["realtime_setup"] == {"rt_priority": 10, "scheduler": "SCHED_FIFO",
                                   "memory_locked": True, "cpu": 0}
    jt = j["jitter"]
    assert jt["periods"] == 300
    assert 0 <= jt["lateness_min_us"] <= jt["lateness_p50_us"] <= jt["lateness_p99_us"] \
        <= jt["lateness_p999_us"] <= jt["lateness_max_us"], jt
    assert jt["overruns"] <= jt["periods"]


def test_a_lockstep_run_has_no_real_time_set_up(short_cycle):
    r = hhv("run", "--cycle", short_cycle, "--no-baseline", "--no-progress", "--json")
    assert r.returncode == 0, r.stderr
    assert "realtime_setup" not in json.loads(r.stdout)


@pytest.mark.parametrize("scheduler, policy", [(None, "SCHED_BATCH"), ("auto", "SCHED_BATCH"),
                                               ("batch", "SCHED_BATCH"), ("normal", "SCHED_OTHER")])
def test_lockstep_runs_under_the_batch_scheduler_unless_told_otherwise(short_cycle, scheduler, policy):
    extra = [] if scheduler is None else ["--scheduler", scheduler]
    r = hhv("run", "--cycle", short_cycle, "--no-baseline", "--no-progress", "--json", *extra)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["scheduler"] == policy


def test_the_batch_scheduler_needs_no_privilege(short_cycle):
    if os.geteuid() != 0:
        pytest.skip("needs root to switch to an unprivileged user")
    r = hhv("run", "--cycle", "ECE15", "--no-baseline", "--no-progress", "--json",
            "--scheduler", "batch", user=65534)  # the built-in cycle: root's tmp is not readable
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["scheduler"] == "SCHED_BATCH"


def test_a_real_time_run_refuses_the_batch_scheduler(short_cycle):
    r = hhv("run", "--mode", "realtime", "--cycle", short_cycle, "--no-baseline", "--no-progress",
            "--scheduler", "batch")
    assert r.returncode == 2
    assert "--scheduler batch: a real-time run needs its wake-ups on time" in one_line(r.stderr)
    r = hhv("run", "--mode", "realtime", "--cycle", short_cycle, "--no-baseline", "--no-progress",
            "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["scheduler"] == "SCHED_OTHER"
