"""hhv-campaign end to end on an embedded LocalCluster (a small ECE15 campaign with a failing
scenario), on an existing Dask scheduler + worker started here on 127.0.0.1, resuming from the
table, and the report's summary and PNGs."""
import os
import re
import signal
import subprocess
import sys
import time

import pyarrow.parquet as pq
import pytest

from campaign_util import SMALL, campaign, write
from hhv_campaign import table as tbl  # noqa: E402 (campaign_util puts tools/ on the path)

# The small campaign plus a scenario the plant rejects (precharge above p_min): 8 runs, 4 fail.
WITH_FAILURES = SMALL + """
[[scenarios]]
name = "nominal"
[[scenarios]]
name = "precharge-above-pmin"
"plant.accumulator.precharge_pressure_Pa" = 130e5
"""


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    d = tmp_path_factory.mktemp("campaign")
    f = write(d / "c.toml", WITH_FAILURES)
    out = d / "t.parquet"
    r = campaign("run", f, "-o", out, "--workers", "2")
    return f, out, r


def test_every_run_is_one_row_with_its_options_and_figures(finished):
    f, out, r = finished
    assert r.returncode == 1, r.stderr  # some runs failed: exit 1, the others kept
    assert "8 runs, 0 already in the table, 8 run now (4 ok, 4 failed)" in r.stderr
    rows = pq.read_table(out).to_pylist()
    assert len(rows) == 8 and len({x["run_id"] for x in rows}) == 8
    assert [x["index"] for x in rows] == list(range(8))
    ok = [x for x in rows if x["status"] == "ok"]
    bad = [x for x in rows if x["status"] != "ok"]
    assert {x["opt.scenario"] for x in ok} == {"nominal"}
    for x in ok:
        assert x["exit_code"] == 0 and x["out.cycle"] == "ECE15" and x["out.fuel_g"] > 0
        assert 0 <= x["out.accumulator.soc_end"] <= 1  # nested JSON keys flattened
        assert x["opt.accumulator"] is True and x["opt.cycle"] == "ECE15"
    assert {(x["opt.plant.accumulator.gas_volume_m3"], x["opt.controller.accumulator.equivalence_factor"])
            for x in ok} == {(0.01, 2.0), (0.01, 3.0), (0.02, 2.0), (0.02, 3.0)}
    for x in bad:
        assert x["status"] == "failed" and x["exit_code"] == 2
        assert x["stderr_tail"].startswith("hhv: error: plant calibration: accumulator.precharge_pressure_Pa")
        assert x["out.fuel_g"] is None
    assert all(x["exec.worker"] not in ("", "serial") for x in rows)


def test_a_second_run_skips_every_run_in_the_table(finished):
    f, out, _ = finished
    before = pq.read_table(out)
    r = campaign("run", f, "-o", out, "--serial")
    assert "8 runs, 8 already in the table, 0 run now" in r.stderr
    assert pq.read_table(out).equals(before)
    # --retry-failed runs the failed ones again (they fail again) and keeps one row per run.
    r = campaign("run", f, "-o", out, "--serial", "--retry-failed")
    assert "8 runs, 4 already in the table, 4 run now (0 ok, 4 failed)" in r.stderr
    assert pq.read_table(out).num_rows == 8


def test_report_writes_the_summary_and_the_plots(finished, tmp_path):
    _, out, _ = finished
    r = campaign("report", out, "-o", tmp_path / "rep")
    assert r.returncode == 0, r.stderr
    assert "| ECE15 | nominal | 4 |" in r.stdout
    assert "Failed runs:" in r.stdout and "precharge_pressure_Pa" in r.stdout
    names = sorted(p.name for p in (tmp_path / "rep").iterdir())
    assert names == ["economy_vs_controller_accumulator_equivalence_factor.png",
                     "economy_vs_plant_accumulator_gas_volume_m3.png",
                     "pareto_fuel_soc_swing.png", "summary.md"]
    for n in names[:3]:
        assert (tmp_path / "rep" / n).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_an_existing_scheduler_and_worker_on_localhost(tmp_path):
    """--scheduler tcp://127.0.0.1:PORT: a `dask scheduler` and one `dask worker` of our own;
    the worker's environment has no hhv_campaign (the task travels by value)."""
    sched_file = tmp_path / "scheduler.json"
    worker_env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    procs = []
    try:
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
             "--port", "0", "--no-dashboard", "--scheduler-file", str(sched_file)],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=worker_env, cwd=tmp_path))
        deadline = time.monotonic() + 60
        while not sched_file.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        import json
        address = json.loads(sched_file.read_text())["address"]
        assert re.fullmatch(r"tcp://127\.0\.0\.1:\d+", address), address
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nworkers", "1",
             "--nthreads", "1", "--no-dashboard", "--name", "external-0"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=worker_env, cwd=tmp_path))
        f = write(tmp_path / "c.toml", SMALL)
        out = tmp_path / "t.parquet"
        r = campaign("run", f, "-o", out, "--scheduler", address)
        assert r.returncode == 0, r.stderr
        assert f"4 run now (4 ok, 0 failed) on {address}" in r.stderr
        rows = pq.read_table(out).to_pylist()
        assert len(rows) == 4 and {x["exec.worker"] for x in rows} == {"external-0"}
        # The same runs serially give the same table apart from timing.
        r = campaign("run", f, "-o", tmp_path / "s.parquet", "--serial")
        assert r.returncode == 0, r.stderr
        assert tbl.comparable(pq.read_table(out)).equals(tbl.comparable(pq.read_table(tmp_path / "s.parquet")))
    finally:
        for p in reversed(procs):
            p.send_signal(signal.SIGTERM)
        for p in reversed(procs):
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()


def test_an_unreachable_scheduler_is_one_line(tmp_path):
    f = write(tmp_path / "c.toml", SMALL)
    r = campaign("run", f, "-o", tmp_path / "t.parquet", "--scheduler", "tcp://127.0.0.1:9")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(
        "hhv-campaign: error: cannot reach the Dask scheduler tcp://127.0.0.1:9"), r.stderr
    assert not (tmp_path / "t.parquet").exists()


def test_list_shows_every_run_with_its_state_and_command_line(finished):
    f, out, _ = finished
    r = campaign("list", f, "-o", out)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) == 8
    assert sum(" ok " in l for l in lines) == 4 and sum(" failed " in l for l in lines) == 4
    assert all("--accumulator --cycle ECE15 --no-baseline" in l for l in lines)
    assert "[controller.accumulator.equivalence_factor=2.0 plant.accumulator.gas_volume_m3=0.01]" in lines[0]


def test_overhead_prints_both_figures_and_leaves_no_table(tmp_path):
    f = write(tmp_path / "c.toml", SMALL)
    r = campaign("overhead", f, "--runs", "2")
    assert r.returncode == 0, r.stderr
    first, second = r.stdout.strip().splitlines()
    m = re.match(r"2 runs of \S+: serial ([\d.]+) s \((\d+) ms/run\); Dask LocalCluster with 1 "
                 r"worker\(s\): ([\d.]+) s = cluster start ([\d.]+) s \+ runs ([\d.]+) s", first)
    assert m, first
    serial_s, dask_s, start_s, runs_s = (float(m.group(i)) for i in (1, 3, 4, 5))
    assert serial_s > 0 and runs_s > 0 and start_s > 0 and dask_s >= start_s + runs_s - 0.01
    m = re.match(r"outside the runs' own wall time: serial ([\d.]+) ms/run, Dask ([\d.]+) ms/run; "
                 r"Dask's cost per run ([+-][\d.]+) ms", second)
    assert m, second
    around_serial, around_dask, cost = (float(m.group(i)) for i in (1, 2, 3))
    # What is outside the runs is part of each mode's time, and the cost is their difference.
    assert 0 <= around_serial < serial_s * 1e3 / 2 and 0 <= around_dask < runs_s * 1e3 / 2
    assert abs(cost - (around_dask - around_serial)) < 0.15
    assert list(tmp_path.iterdir()) == [tmp_path / "c.toml"]  # the tables were temporary
