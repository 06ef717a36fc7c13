"""The C++ port against the thesis' own MATLAB code (Appendices A and C, extracted from the
thesis text at run time) run in GNU Octave: per sample, the same α̂m and the same efficiency."""
import csv
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

HHV = Path(os.environ.get("HHV_BIN", "build/bin")) / "hhv"
SHARED = Path(os.environ.get("HHV_SHARED_DIR", "../shared"))
SOURCE = Path(os.environ.get("HHV_SOURCE_DIR", "."))
THESIS = SHARED / "seed" / "thesis-hydraulic-hybrid-drivetrain.txt"
RUNNER = SOURCE / "tools" / "thesis-octave" / "run_thesis_code.py"


def need(path):
    if not path.exists():
        pytest.skip(f"absent: {path} (../shared beside the checkout)")
    return path


@pytest.mark.skipif(shutil.which("octave-cli") is None, reason="octave-cli absent (tools/setup.sh installs Debian's octave)")
@pytest.mark.parametrize("name,conventional", [("nycccol.txt", False), ("hwycol.txt", False), ("hwycol.txt", True)])
def test_port_matches_thesis_code_in_octave(tmp_path, name, conventional):
    cycle = need(SHARED / "cycles" / name)
    oct_csv = tmp_path / "octave.csv"
    cmd = [sys.executable, str(RUNNER), str(need(THESIS)), str(cycle), str(oct_csv)]
    if conventional:
        cmd.append("--conventional")
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=1800)
    assert r.returncode == 0, r.stderr
    octave = [list(map(float, line.split(","))) for line in oct_csv.read_text().splitlines()]
    cpp_csv = tmp_path / "cpp.csv"
    r = subprocess.run([str(HHV), "reference", "--cycle", str(cycle), "--samples", str(cpp_csv)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    cpp = list(csv.DictReader(cpp_csv.open()))
    assert len(cpp) == len(octave)
    for o, c in zip(octave, cpp):
        eff = float(c["conventional_efficiency"] if conventional else c["efficiency"])
        mpg = float(c["conventional_fuel_economy_mpg"] if conventional else c["fuel_economy_mpg"])
        alpha = 0.0 if conventional else float(c["alpha_hat_m"])
        assert o[0] == float(c["time_s"])
        assert o[9] == pytest.approx(alpha, abs=1e-8), f"t={o[0]}"
        assert o[1] == pytest.approx(eff, rel=1e-8), f"t={o[0]}"
        assert o[2] == pytest.approx(mpg, rel=1e-8, abs=1e-8), f"t={o[0]}"
