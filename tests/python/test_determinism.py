"""Determinism of lockstep runs: `hhv run --trace/--csv/--json` and `hhv reference --samples` give
byte-identical files on every run, and between this build and another build type of the same
sources (build/ Release vs build-asan/ RelWithDebInfo+sanitizers or build-debug/ Debug).
Wall-clock fields of --json (wall_s, realtime_factor, …) are the only ones left out; see
docs/determinism.md."""
import json
import os
import subprocess
from pathlib import Path

import pytest

BIN = Path(os.environ.get("HHV_BIN", "build/bin")).resolve()
SOURCE = Path(os.environ.get("HHV_SOURCE_DIR", ".")).resolve()
HHV = BIN / "hhv"
WALL_CLOCK_KEYS = ("wall", "realtime_factor", "elapsed")


def newest_source_mtime() -> float:
    """Modification time of the newest file `hhv` is built from (host/, firmware/include/)."""
    newest = 0.0
    for root in (SOURCE / "host", SOURCE / "firmware" / "include"):
        for f in root.rglob("*"):
            if f.suffix in (".cpp", ".hpp", ".h", ".txt"):
                newest = max(newest, f.stat().st_mtime)
    return newest


def up_to_date(tree: Path) -> bool:
    """True if `tree`'s hhv was linked after the newest source change: built from these sources."""
    exe = tree / "bin" / "hhv"
    return exe.exists() and exe.stat().st_mtime >= newest_source_mtime()


def other_builds():
    """Other build trees' hhv (a different build type of the same sources): only trees that
    are up to date with the sources, like this one, are compared; a stale tree would differ
    for the honest reason that its sources do."""
    mine = BIN.parent.name
    if not up_to_date(BIN.parent):
        return []
    out = []
    for tree in ("build", "build-asan", "build-debug"):
        exe = SOURCE / tree / "bin" / "hhv"
        if tree != mine and exe.exists() and up_to_date(SOURCE / tree):
            out.append(exe)
    return out


def has(sub):
    return HHV.exists() and subprocess.run([HHV, sub, "--help"], capture_output=True).returncode == 0


def without_wall_clock(obj):
    if isinstance(obj, dict):
        return {k: without_wall_clock(v) for k, v in obj.items()
                if not any(w in k for w in WALL_CLOCK_KEYS)}
    if isinstance(obj, list):
        return [without_wall_clock(v) for v in obj]
    return obj


def lockstep_run(exe, out_dir, controller):
    out_dir.mkdir(parents=True, exist_ok=True)
    trace, csv = out_dir / "run.log", out_dir / "run.csv"
    p = subprocess.run([exe, "run", "--no-progress", "--json", "--controller", controller,
                        "--trace", trace, "--csv", csv], capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stderr
    return trace.read_bytes(), csv.read_bytes(), without_wall_clock(json.loads(p.stdout))


def reference_samples(exe, out_dir, algorithm):
    out_dir.mkdir(parents=True, exist_ok=True)
    samples = out_dir / "samples.csv"
    p = subprocess.run([exe, "reference", "--json", "--algorithm", algorithm, "--samples", samples],
                       capture_output=True, text=True, timeout=900)
    assert p.returncode == 0, p.stderr
    return samples.read_bytes(), json.loads(p.stdout)


def first_difference(a: bytes, b: bytes) -> str:
    la, lb = a.splitlines(), b.splitlines()
    for i, (x, y) in enumerate(zip(la, lb)):
        if x != y:
            return f"line {i + 1}: {x[:120]!r} vs {y[:120]!r}"
    return f"lengths {len(la)} vs {len(lb)} lines"


@pytest.mark.parametrize("controller", ["optimal", "thesis"])
def test_lockstep_run_is_byte_identical_run_to_run(tmp_path, controller):
    if not has("run"):
        pytest.skip("'hhv run' not in this build")
    a = lockstep_run(HHV, tmp_path / "a", controller)
    b = lockstep_run(HHV, tmp_path / "b", controller)
    assert a[0] == b[0], "trace differs: " + first_difference(a[0], b[0])
    assert a[1] == b[1], "CSV differs: " + first_difference(a[1], b[1])
    assert a[2] == b[2]
    assert a[0].count(b"\n") > 1000, "the trace should hold the whole run"


@pytest.mark.parametrize("controller", ["optimal", "thesis"])
def test_lockstep_run_is_byte_identical_across_build_types(tmp_path, controller):
    others = other_builds()
    if not has("run") or not others:
        pytest.skip("needs 'hhv run' in this build and another build tree (build/, build-asan/, "
                    "build-debug/), both linked after the newest source change")
    mine = lockstep_run(HHV, tmp_path / "mine", controller)
    for exe in others:
        theirs = lockstep_run(exe, tmp_path / exe.parent.parent.name, controller)
        where = f"{HHV} vs {exe}"
        assert mine[0] == theirs[0], f"{where}: trace differs: " + first_difference(mine[0], theirs[0])
        assert mine[1] == theirs[1], f"{where}: CSV differs: " + first_difference(mine[1], theirs[1])
        assert mine[2] == theirs[2], where


@pytest.mark.parametrize("algorithm", ["thesis", "optimal"])
def test_reference_samples_are_byte_identical_across_runs_and_builds(tmp_path, algorithm):
    if not has("reference"):
        pytest.skip(f"{HHV} not built")
    a = reference_samples(HHV, tmp_path / "a", algorithm)
    b = reference_samples(HHV, tmp_path / "b", algorithm)
    assert a == b
    for exe in other_builds():
        c = reference_samples(exe, tmp_path / exe.parent.parent.name, algorithm)
        assert a[0] == c[0], f"{HHV} vs {exe}: " + first_difference(a[0], c[0])
        assert a[1] == c[1]
