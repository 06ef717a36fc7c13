# `hhv maps` and `--controller map` from the command line: the committed maps are fresh, a stale
# header is reported in one line, and the map mode runs the closed loop like the optimiser.
"""`hhv maps --check` on the committed header exits 0 and on an edited copy exits 1 with one
line naming the file; `--summary` prints breakpoints, bytes and misses; `hhv run --controller
map` runs (its JSON names the controller) and on HWFET commands as the online optimiser does."""
import json
import os
import subprocess
from pathlib import Path

import pytest

SOURCE = Path(os.environ.get("HHV_SOURCE_DIR", Path(__file__).resolve().parents[2]))
HHV = Path(os.environ.get("HHV_BIN", SOURCE / "build" / "bin")) / "hhv"
SHARED = Path(os.environ.get("HHV_SHARED_DIR", SOURCE.parent / "shared"))
HEADER = SOURCE / "firmware" / "include" / "hhv" / "control" / "generated" / "alpha_map.hpp"
HWFET = SHARED / "cycles" / "hwycol.txt"


def hhv(*args, timeout=600):
    if not HHV.is_file():
        pytest.fail(f"{HHV} is not built: run 'cmake --build --preset default'")
    return subprocess.run([str(HHV), *map(str, args)], capture_output=True, text=True,
                          timeout=timeout)


def test_committed_maps_are_fresh_and_a_stale_copy_is_reported(tmp_path):
    r = hhv("maps", "--check", HEADER)
    assert r.returncode == 0, r.stderr
    stale = tmp_path / "alpha_map.hpp"
    stale.write_text(HEADER.read_text().replace("0.5f", "0.25f", 1))
    r = hhv("maps", "--check", stale)
    assert r.returncode == 1
    lines = r.stderr.splitlines()
    assert len(lines) == 1 and str(stale) in lines[0] and "hhv maps --output" in lines[0]
    r = hhv("maps", "--check", tmp_path / "absent.hpp")
    assert r.returncode == 2 and r.stderr.startswith("hhv: error: cannot read")


def test_maps_written_to_a_file_equal_the_committed_header_and_summary_is_json(tmp_path):
    out = tmp_path / "maps.hpp"
    r = hhv("maps", "--output", out, "--summary")
    assert r.returncode == 0, r.stderr
    assert out.read_text() == HEADER.read_text()
    summary = json.loads(r.stderr.strip().splitlines()[-1])
    assert summary["bytes"] > 0 and len(summary["gears"]) == 5
    assert all(g["cells_without_fallback"] == 0 for g in summary["gears"])


def test_run_with_the_map_controller():
    r = hhv("run", "--controller", "map", "--no-baseline", "--no-progress", "--json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout)["controller"] == "map"


def test_map_controller_commands_as_the_optimiser_does_on_hwfet():
    if not HWFET.exists():
        pytest.skip(f"{HWFET} is absent: the HWFET comparison needs ../shared/cycles/hwycol.txt")
    runs = {}
    for controller in ("optimal", "map"):
        r = hhv("run", "--cycle", HWFET, "--controller", controller, "--no-baseline",
                "--no-progress", "--json")
        assert r.returncode == 0, r.stderr
        runs[controller] = json.loads(r.stdout)
    assert runs["map"]["cvt_active_share"] > 0
    assert runs["map"]["cvt_active_share"] == pytest.approx(runs["optimal"]["cvt_active_share"],
                                                            abs=1e-3)
    assert runs["map"]["fuel_economy_mpg"] == pytest.approx(runs["optimal"]["fuel_economy_mpg"],
                                                            rel=1e-3)
