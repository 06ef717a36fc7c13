"""Golden tests of `hhv reference`: the thesis' conventional columns (Tables 4-1/4-2) reproduced
to ±0.01, the hybrid algorithms' relations, the JSON schema, and one-line errors."""
import csv
import json
import os
import subprocess
from pathlib import Path

import pytest

HHV = Path(os.environ.get("HHV_BIN", "build/bin")) / "hhv"
CYCLES = Path(os.environ.get("HHV_SHARED_DIR", "../shared")) / "cycles"

# Thesis Tables 4-1 and 4-2, conventional column: (avg efficiency %, avg fuel economy mpg).
THESIS_CONVENTIONAL = {"nycccol.txt": (15.33, 24.33), "hwycol.txt": (17.59, 29.24)}


def cycle(name):
    path = CYCLES / name
    if not path.exists():
        pytest.skip(f"EPA cycle absent: expected {path} (../shared/cycles beside the checkout)")
    return path


def reference(*args):
    out = subprocess.run([str(HHV), "reference", *args], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    return out.stdout


@pytest.mark.parametrize("name", sorted(THESIS_CONVENTIONAL))
def test_conventional_columns_reproduce_the_thesis(name):
    j = json.loads(reference("--cycle", str(cycle(name)), "--json"))
    eff, mpg = THESIS_CONVENTIONAL[name]
    assert j["conventional"]["avg_efficiency_pct"] == pytest.approx(eff, abs=0.01)
    assert j["conventional"]["avg_fuel_economy_mpg"] == pytest.approx(mpg, abs=0.01)
    assert set(j) >= {"cycle", "samples", "algorithm", "conventional", "hybrid", "improvement_pct"}
    for side in ("conventional", "hybrid"):
        assert set(j[side]) >= {"avg_efficiency_pct", "avg_fuel_economy_mpg", "cycle_fuel_economy_mpg"}
    assert "active_samples" in j["hybrid"]
    assert j["samples"] == {"nycccol.txt": 599, "hwycol.txt": 766}[name]


def samples(path, algorithm, tmp_path):
    out = tmp_path / f"{algorithm}.csv"
    reference("--cycle", str(path), "--algorithm", algorithm, "--samples", str(out))
    with open(out) as f:
        return list(csv.DictReader(f))


@pytest.mark.parametrize("name", sorted(THESIS_CONVENTIONAL))
def test_hybrid_never_worse_and_optimal_beats_thesis_on_every_sample(name, tmp_path):
    path = cycle(name)
    thesis = samples(path, "thesis", tmp_path)
    optimal = samples(path, "optimal", tmp_path)
    assert len(thesis) == len(optimal)
    for t, o in zip(thesis, optimal):
        conv = float(t["conventional_efficiency"])
        assert float(t["efficiency"]) >= conv  # Appendix C keeps a root only if it improves
        assert 0.0 <= float(t["alpha_hat_m"]) <= 1.0
        if float(t["alpha_hat_m"]) > 0:
            assert max(float(t["g1"]), float(t["g2"]), float(t["g3"])) <= 0
        # The bounded search is at least as good as Appendix C on every sample (1e-9 slack).
        assert float(o["efficiency"]) >= float(t["efficiency"]) - 1e-9, t["time_s"]
    j_t = json.loads(reference("--cycle", str(path), "--json"))
    j_o = json.loads(reference("--cycle", str(path), "--json", "--algorithm", "optimal"))
    assert j_o["hybrid"]["avg_efficiency_pct"] >= j_t["hybrid"]["avg_efficiency_pct"] - 1e-9
    assert j_t["hybrid"]["avg_efficiency_pct"] >= j_t["conventional"]["avg_efficiency_pct"]


def test_builtin_default_cycle_runs_and_prints_the_table():
    out = reference()
    assert "ECE15" in out and "Average Efficiency" in out and "Average Fuel Economy" in out


def test_profile_prints_the_efficiency_curve():
    lines = reference("--profile", "10,0", "--points", "11").strip().splitlines()
    rows = list(csv.DictReader(lines[1:]))
    assert len(rows) == 11
    assert float(rows[0]["alpha_hat_m"]) == 0 and float(rows[-1]["alpha_hat_m"]) == 1
    assert float(rows[0]["drivetrain_efficiency"]) == 1.0


@pytest.mark.parametrize(
    "text,line,reason",
    [
        ("T\nH\n0\t0\n1\tfast\n", 4, "not a number"),
        ("T\nH\n0\t0\n0\t5\n", 4, "time does not increase"),
        ("T\nH\n0\t0\n1\tNaN\n", 4, "NaN"),
        ("T\nH\n0\t0\n1\n", 4, "missing speed column"),
        ("T\nH\n0\t-2\n", 3, "negative speed"),
    ],
)
def test_malformed_cycle_file_gets_one_line_and_exit_2(tmp_path, text, line, reason):
    bad = tmp_path / "bad.txt"
    bad.write_text(text)
    out = subprocess.run([str(HHV), "reference", "--cycle", str(bad)], capture_output=True, text=True)
    assert out.returncode == 2
    assert out.stdout == ""
    err = out.stderr.strip().splitlines()
    assert len(err) == 1, err
    assert f"{bad}:{line}:" in err[0] and reason in err[0]


@pytest.mark.parametrize("args", [["reference", "--bogus"], ["reference", "--algorithm", "magic"],
                                  ["nosuchcommand"], ["reference", "--cycle", "/nonexistent"]])
def test_bad_command_lines_get_one_line_and_nonzero_exit(args):
    out = subprocess.run([str(HHV), *args], capture_output=True, text=True)
    assert out.returncode == 2
    assert len(out.stderr.strip().splitlines()) == 1, out.stderr
