# hhv-trace on traces made by the closed loop, `hhv run --trace`: its fuel economy agrees with the
# run's own summary within 1 %, and the same trace as .asc and .blf gives the same summary and plots.
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

SOURCE = Path(os.environ.get("HHV_SOURCE_DIR", Path(__file__).resolve().parents[2]))
DBC = SOURCE / "can_dbc" / "hhv.dbc"
HHV = Path(os.environ.get("HHV_BIN", SOURCE / "build" / "bin")) / "hhv"
HHV_TRACE = Path(sys.executable).parent / "hhv-trace"


def trace_tool(*args):
    r = subprocess.run([str(HHV_TRACE), "--dbc", str(DBC), "--no-progress", *map(str, args)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    return r


def run_help() -> str:
    if not HHV.is_file():
        pytest.skip(f"{HHV} not built yet; build the default preset")
    r = subprocess.run([str(HHV), "run", "--help"], capture_output=True, text=True, timeout=60)
    if r.returncode != 0 or "--trace" not in r.stdout:
        pytest.skip(f"{HHV} has no `run --trace` subcommand yet (the closed loop is in progress)")
    return r.stdout


def mpg_of(result: dict):
    """The run's own fuel economy: top-level fuel_economy_mpg, else the first one outside
    the controller-off baseline."""
    if "fuel_economy_mpg" in result:
        return result["fuel_economy_mpg"]
    stack = [("", result)]
    while stack:
        path, node = stack.pop(0)
        if isinstance(node, dict):
            for k, v in node.items():
                if k == "fuel_economy_mpg" and "baseline" not in path and "conventional" not in path:
                    return v
                stack.append((f"{path}.{k}", v))
    pytest.fail(f"`hhv run --json` has no fuel_economy_mpg outside the baseline: {sorted(result)}")


@pytest.fixture(scope="module")
def hhv_run(tmp_path_factory):
    help_text = run_help()
    log = tmp_path_factory.mktemp("run") / "ece15.log"
    cmd = [str(HHV), "run", "--cycle", "ECE15", "--trace", str(log), "--json"]
    cmd += [f for f in ("--no-baseline", "--no-progress") if f in help_text]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return log, json.loads(r.stdout)


@pytest.fixture(scope="module")
def run_summary(hhv_run):
    return json.loads(trace_tool("summary", hhv_run[0], "--json").stdout)


def test_fuel_economy_agrees_with_hhv_run_within_1_percent(hhv_run, run_summary):
    log, result = hhv_run
    s = run_summary
    assert s["fuel_economy_mpg"] == pytest.approx(mpg_of(result), rel=0.01)
    if "distance_m" in result:
        assert s["distance_m"] == pytest.approx(result["distance_m"], rel=0.01)
    assert s["frames"]["malformed_lines"] == 0 and s["frames"]["crc_errors"] == 0
    assert s["controller_states"], "ECU_STATUS states missing from the hhv run trace"
    # The default mode sends no PLANT_ACCUM/ECU_ENERGY: no accumulator section.
    assert s["accumulator"] is None and "PLANT_ACCUM" not in s["messages"]


@pytest.mark.parametrize("suffix", [".asc", ".blf"])
def test_converted_hhv_run_trace_gives_the_same_summary(hhv_run, run_summary, tmp_path, suffix):
    log, _ = hhv_run
    out = tmp_path / f"ece15{suffix}"
    trace_tool("convert", log, out)
    a = run_summary
    b = json.loads(trace_tool("summary", out, "--json").stdout)
    for key in ("duration_s", "distance_m", "fuel_g", "fuel_economy_mpg", "cvt_active_share"):
        assert b[key] == pytest.approx(a[key], rel=1e-6, abs=1e-9), key
    assert b["controller_states"] == pytest.approx(a["controller_states"])


@pytest.mark.parametrize("suffix", [".log", ".blf"])
def test_plot_works_on_hhv_run_trace(hhv_run, tmp_path, suffix):
    log, _ = hhv_run
    src = log
    if suffix != ".log":
        src = tmp_path / f"ece15{suffix}"
        trace_tool("convert", log, src)
    out = tmp_path / "figs"
    trace_tool("plot", src, "-o", out)
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert {"speed.png", "alpha.png", "bsfc.png"} <= set(pngs), pngs
