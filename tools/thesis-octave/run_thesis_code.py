#!/usr/bin/env python3
"""Runs the thesis' own MATLAB code (Appendices A and C, extracted at run time from the thesis
text in ../shared/seed) in GNU Octave, as an independent oracle for the C++ port.

Usage: run_thesis_code.py THESIS.txt CYCLE.txt OUT.csv [--conventional]
Writes Appendix C's history array (t, Eta, dmpg, g1..g5, h, alpha_hat_m) per sample to OUT.csv.
Edits to the printed code, all mechanical: page numbers dropped; dlmread skips EPA's two header
lines and takes the file name as an argument; the subfunction myFunc goes to its own file
(Octave scripts need that). --conventional runs objFun at alpha_hat_m = 0 (Appendix B's loop,
whose history line references an undefined `e` and cannot run as printed).
"""
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path


def extract(thesis: str) -> tuple[str, str, str]:
    """Returns (objFun.m, HHV.m, myFunc.m) sources from the thesis text."""
    def clean(s: str) -> str:
        return "\n".join(l for l in s.splitlines() if not re.fullmatch(r"\s*\d+\s*", l)) + "\n"

    a = thesis.index("function [Eta,dmpg,g,h] = objFun")
    b = thesis.rindex("APPENDIX B. MATLAB FUNCTION convTrans")
    objfun = clean(thesis[a:b])
    c = thesis.index("function [hist,avg] = HHV(flag)")
    hhv = clean(thesis[c:])
    hhv = hhv.replace("function [hist,avg] = HHV(flag)", "function [hist,avg] = HHV(flag, file)")
    hhv = hhv.replace("M = dlmread('nycccol.txt');", "M = dlmread(file, '\\t', 2, 0);")
    hhv = hhv.replace("M = dlmread('hwycol.txt');", "M = dlmread(file, '\\t', 2, 0);")
    head, _, tail = hhv.partition("function h = myFunc")
    head = head.replace("avg(2) = mean(hist(:,3)); end", "avg(2) = mean(hist(:,3));\nend")
    return objfun, head, "function h = myFunc" + tail


def main(argv: list[str]) -> int:
    if len(argv) < 4:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    thesis, cycle, out = (Path(p).resolve() for p in argv[1:4])
    conventional = "--conventional" in argv
    if shutil.which("octave-cli") is None:
        print("run_thesis_code: octave-cli not found (Debian package octave)", file=sys.stderr)
        return 2
    objfun, hhv, myfunc = extract(thesis.read_text(encoding="utf-8", errors="replace"))
    with tempfile.TemporaryDirectory() as d:
        Path(d, "objFun.m").write_text(objfun)
        Path(d, "HHV.m").write_text(hhv)
        Path(d, "myFunc.m").write_text(myfunc)
        if conventional:
            Path(d, "conventional.m").write_text(
                "function hist = conventional(file)\n"
                "M = dlmread(file, '\\t', 2, 0); M(:,2) = M(:,2)*0.45; M(:,3) = [0; diff(M(:,2))];\n"
                "hist = zeros(size(M,1), 10);\n"
                "for i = 1:size(M,1)\n"
                "  [Eta,dmpg,g,h] = objFun(M(i,2),M(i,3),0);\n"
                "  hist(i,:) = [M(i,1) Eta dmpg g(1) g(2) g(3) g(4) g(5) h 0];\nend\nend\n")
            call = f"hist = conventional('{cycle}');"
        else:
            call = f"[hist, avg] = HHV(1, '{cycle}');"
        script = f"warning('off','all'); {call} dlmwrite('{out}', hist, 'precision', 17);"
        r = subprocess.run(["octave-cli", "--no-gui", "--quiet", "--eval", script], cwd=d,
                           capture_output=True, text=True, timeout=1800)
        if r.returncode != 0:
            errors = [l for l in r.stderr.splitlines() if l.startswith("error:")]
            print(f"run_thesis_code: octave failed: {errors[0] if errors else r.stderr.strip()}",
                  file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
