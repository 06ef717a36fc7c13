# hhv-trace summary on synthesised traces with known answers: constant runs (distance, fuel, mpg,
# shares, timing, bus load), the same trace in .asc/.blf/.csv/.trc, and a replay of `hhv reference`.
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
BIN = Path(os.environ.get("HHV_BIN", SOURCE / "build" / "bin"))
HHV_TRACE = Path(sys.executable).parent / "hhv-trace"
MESSAGES = 7  # frames per 10 ms step in the contract


def summary(log: Path) -> dict:
    r = subprocess.run([str(HHV_TRACE), "--dbc", str(DBC), "--no-progress", "summary", str(log), "--json"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "Traceback" not in r.stderr
    return json.loads(r.stdout)


@pytest.fixture(scope="module")
def db():
    return cantools.database.load_file(str(DBC))


@pytest.fixture(scope="module")
def constant_log(tmp_path_factory, db):
    # 12.34 s at 13.5 m/s burning 1.875 g/s, alpha_hat_m 0.42, ACTIVE.
    path = tmp_path_factory.mktemp("const") / "constant.log"
    synth.write(path, synth.steps(db, 1234, synth.constant_run(13.5, 1.875, alpha_hat_m=0.42)))
    return path


def test_console_script_is_installed():
    assert HHV_TRACE.is_file(), f"{HHV_TRACE} missing: run tools/setup.sh (pip install -e tools)"
    r = subprocess.run([str(HHV_TRACE), "--help"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and "summary" in r.stdout


def test_constant_run_gives_known_distance_fuel_and_economy(constant_log):
    s = summary(constant_log)
    duration = 1234 * 0.01
    assert s["time_base"].startswith("PLANT_SYNC")
    assert s["duration_s"] == pytest.approx(duration, rel=1e-9)
    assert s["distance_m"] == pytest.approx(13.5 * duration, rel=1e-6)
    assert s["fuel_g"] == pytest.approx(1.875 * duration, rel=1e-6)
    litres = 1.875 * duration / 718.95
    mpg = (13.5 * duration / 1609.344) / (litres / 3.785411784)
    assert s["fuel_economy_mpg"] == pytest.approx(mpg, rel=1e-6)
    assert s["cvt_active_share"] == pytest.approx(1.0)
    assert s["alpha_hat_m"]["mean"] == pytest.approx(0.42, abs=1e-4)
    assert s["controller_states"] == {"ACTIVE": pytest.approx(1.0)}


def test_per_message_timing_and_no_faults_on_a_clean_trace(constant_log):
    s = summary(constant_log)
    assert s["frames"]["data"] == 1234 * MESSAGES
    assert s["frames"]["accepted"] == 1234 * MESSAGES
    assert len(s["messages"]) == MESSAGES
    for name, m in s["messages"].items():
        assert m["count"] == 1234, name
        assert m["mean_period_ms"] == pytest.approx(10.0, abs=1e-6), name
        assert m["jitter_ms"]["max"] < 1e-6, name
        assert m["longest_gap_ms"] == pytest.approx(10.0, abs=1e-6), name
        assert m["crc_errors"] == m["counter_errors"] == m["dlc_errors"] == 0, name


def test_bus_load_matches_the_dbc_worst_case(constant_log):
    sys.path.insert(0, str(SOURCE / "can_dbc"))
    try:
        import busload
    finally:
        sys.path.pop(0)
    # Every DBC message at its cycle time but PLANT_ACCUM and ECU_ENERGY, sent only in the
    # accumulator mode (docs/accumulator.md) and not in this log.
    expected = sum(m.load_pct for m in busload.compute(DBC).messages
                   if m.name not in ("PLANT_ACCUM", "ECU_ENERGY"))
    s = summary(constant_log)
    assert s["bus_load"]["bitrate_bit_s"] == 500000
    assert s["bus_load"]["worst_case_pct"] == pytest.approx(expected, rel=1e-3)


def test_mixed_states_and_inactive_cvt_are_time_shares(tmp_path, db):
    # First 300 steps STANDBY with alpha 0, then 100 steps ACTIVE with alpha 0.8.
    idle = synth.constant_run(5.0, 1.0, alpha_hat_m=0.0, state=1)
    active = synth.constant_run(5.0, 1.0, alpha_hat_m=0.8, state=2)
    path = tmp_path / "mixed.log"
    synth.write(path, synth.steps(db, 400, lambda k: idle(k) if k < 300 else active(k)))
    s = summary(path)
    assert s["cvt_active_share"] == pytest.approx(0.25, abs=1e-9)
    assert s["controller_states"]["STANDBY"] == pytest.approx(0.75, abs=1e-9)
    assert s["controller_states"]["ACTIVE"] == pytest.approx(0.25, abs=1e-9)
    assert s["alpha_hat_m"]["max"] == pytest.approx(0.8, abs=1e-4)
    assert s["alpha_hat_m"]["mean_when_active"] == pytest.approx(0.8, abs=1e-4)


@pytest.mark.parametrize("suffix", [".asc", ".blf", ".csv", ".trc", ".db"])
def test_the_same_trace_in_other_formats_gives_the_same_summary(constant_log, tmp_path, suffix):
    out = tmp_path / f"constant{suffix}"
    r = subprocess.run([str(HHV_TRACE), "--no-progress", "convert", str(constant_log), str(out)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    a, b = summary(constant_log), summary(out)
    for key in ("duration_s", "distance_m", "fuel_g", "fuel_economy_mpg", "cvt_active_share"):
        assert b[key] == pytest.approx(a[key], rel=1e-6), key
    assert b["frames"]["accepted"] == a["frames"]["accepted"]
    for name in a["messages"]:
        assert b["messages"][name]["count"] == a["messages"][name]["count"]
        assert b["messages"][name]["mean_period_ms"] == pytest.approx(a["messages"][name]["mean_period_ms"], abs=1e-3)


def test_replayed_reference_run_agrees_with_hhv_reference_within_1_percent(tmp_path, db):
    hhv = BIN / "hhv"
    if not hhv.is_file():
        pytest.skip(f"{hhv} not built; build the default preset")
    samples = tmp_path / "ref.csv"
    r = subprocess.run([str(hhv), "reference", "--json", "--samples", str(samples)],
                       capture_output=True, text=True, timeout=300)
    if r.returncode != 0:
        pytest.skip(f"hhv reference failed: {r.stderr.strip()}")
    ref = json.loads(r.stdout)
    n, profile = synth.from_reference_samples(samples)
    log = tmp_path / "ref.log"
    synth.write(log, synth.steps(db, n, profile))
    s = summary(log)
    assert s["distance_m"] == pytest.approx(ref["distance_m"], rel=1e-3)
    assert s["fuel_g"] == pytest.approx(ref["hybrid"]["fuel_g"], rel=1e-2)
    assert s["fuel_economy_mpg"] == pytest.approx(ref["hybrid"]["cycle_fuel_economy_mpg"], rel=1e-2)


@pytest.mark.parametrize("order", [synth.ORDER,  # the contract: PLANT_SYNC first
                                   ("PLANT_WHEEL", "PLANT_DEMAND", "PLANT_ENGINE", "PLANT_CVT",
                                    "PLANT_SYNC", "ECU_COMMAND", "ECU_STATUS")])  # as hhv run sends
def test_lockstep_faster_than_real_time_integrates_on_the_simulation_clock(tmp_path, db, order):
    # 500 steps logged 0.2 ms apart on the wall clock (50x real time): the totals must follow
    # PLANT_SYNC's 10 ms steps, the timing statistics the log.
    path = tmp_path / "fast.log"
    profile = synth.constant_run(20.0, 3.0, alpha_hat_m=0.3)
    synth.write(path, synth.steps(db, 500, profile, start_time_s=1000.0, log_step_s=0.0002, order=order))
    s = summary(path)
    assert s["duration_s"] == pytest.approx(5.0, rel=1e-9)
    assert s["distance_m"] == pytest.approx(100.0, rel=1e-6)
    assert s["fuel_g"] == pytest.approx(15.0, rel=1e-6)
    assert s["frames"]["accepted"] == 500 * MESSAGES and s["frames"]["before_first_sync"] == 0
    assert s["messages"]["PLANT_ENGINE"]["mean_period_ms"] == pytest.approx(0.2, rel=1e-6)
    assert s["bus_load"]["worst_case_pct_at_real_time"] == pytest.approx(
        s["bus_load"]["worst_case_pct"] / 50, rel=0.01)
