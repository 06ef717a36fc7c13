#!/usr/bin/env python3
# Writes a vector for the vector runner (docs/mcu.md): `eval` or `optimise` records from an EPA
# drive cycle (mph x 0.45, backward-difference acceleration, as Appendix B) and hard points.
"""Make an input vector for hhv_vector_runner.

Every number is written as the hex float of its float32 rounding, so the float MCU image, the
float host build and the double host build all read exactly the same inputs.
"""
import argparse
import math
import struct
import sys

MPH_TO_M_S = 0.45  # Appendix B: M(:,2)*0.45
DEFAULT_ALPHAS = (0.0, 0.3, 0.7, 1.0)

# (v m/s, dv/dt m/s^2, alpha_m, why) -- points where float and branch logic are most fragile.
HARD_POINTS = (
    (0.0, 0.0, 0.0, "standstill, CVT idle"),
    (0.0, 0.0, 1.0, "standstill, motor at full displacement"),
    (0.0, 2.5, 0.5, "launch from rest"),
    (10.0, -3.0, 0.5, "hard braking: negative wheel torque"),
    (4.47, 0.5, 0.5, "gear 1/2 shift speed"),
    (17.5, 0.2, 0.5, "gear 4/5 shift speed"),
    (35.0, 0.0, 0.5, "cruise above the highway cycle"),
    (40.0, 3.0, 1.0, "beyond wide-open throttle (g1 > 0)"),
    (12.0, 1.0, 1e-6, "alpha_m barely above zero"),
    (12.0, 1.0, -0.1, "alpha_m below its bound (g4 > 0)"),
    (12.0, 1.0, 1.1, "alpha_m above its bound (g5 > 0)"),
    (25.0, -0.05, 0.5, "coasting: torque near zero, fuel economy large"),
)


def f32(x):
    """x rounded to float32, as a Python float."""
    return struct.unpack("<f", struct.pack("<f", x))[0]


def hexf(x):
    """Hex float text of x rounded to float32 (exact for any reader)."""
    y = f32(x)
    if math.isnan(y):
        return "nan"
    if math.isinf(y):
        return "inf" if y > 0 else "-inf"
    return y.hex()


def read_epa_cycle(path):
    """(seconds, mph) pairs of an EPA schedule: two header lines, then `seconds<TAB>mph`."""
    samples = []
    with open(path, encoding="latin-1") as f:
        for number, line in enumerate(f, start=1):
            if number <= 2 or not line.strip():
                continue
            fields = line.split()
            if len(fields) < 2:
                raise ValueError(f"{path}:{number}: expected 'seconds<TAB>mph'")
            samples.append((float(fields[0]), float(fields[1])))
    if len(samples) < 2:
        raise ValueError(f"{path}: fewer than two samples")
    return samples


def cycle_points(samples, every=1):
    """(t_us, v, a) for every `every`-th sample; a is the backward difference of the whole
    schedule (a = 0 at the first sample)."""
    points = []
    for i, (t, mph) in enumerate(samples):
        if i % every:
            continue
        v = mph * MPH_TO_M_S
        if i == 0:
            a = 0.0
        else:
            t0, mph0 = samples[i - 1]
            a = (v - mph0 * MPH_TO_M_S) / (t - t0)
        points.append((int(round(t * 1e6)), v, a))
    return points


def cycle_records(samples, every=1, alphas=DEFAULT_ALPHAS):
    """`eval` records (t_us, v, a, alpha): each cycle point with each alpha."""
    return [(t, v, a, alpha) for t, v, a in cycle_points(samples, every) for alpha in alphas]


def hard_point_records(start_us):
    """The HARD_POINTS as records, one per millisecond from start_us."""
    return [(start_us + 1000 * k, v, a, alpha) for k, (v, a, alpha, _) in enumerate(HARD_POINTS)]


def write_vector(out, records, comment=""):
    """Writes the header and the records: (t_us, v, a, alpha) as `eval`, (t_us, v, a) as
    `optimise`."""
    out.write("hhv-vector 1\n")
    if comment:
        out.write(f"# {comment}\n")
    out.write("# t_us eval v_m_s a_m_s2 alpha_m | t_us optimise v_m_s a_m_s2  (float32 hex)\n")
    for record in records:
        if len(record) == 4:
            t_us, v, a, alpha = record
            out.write(f"{t_us} eval {hexf(v)} {hexf(a)} {hexf(alpha)}\n")
        else:
            t_us, v, a = record
            out.write(f"{t_us} optimise {hexf(v)} {hexf(a)}\n")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--cycle", help="EPA schedule file, e.g. ../shared/cycles/nycccol.txt")
    parser.add_argument("--every", type=int, default=1, help="use every N-th second (default 1)")
    parser.add_argument("--alphas", default=",".join(str(a) for a in DEFAULT_ALPHAS),
                        help="comma-separated motor displacement ratios per sample")
    parser.add_argument("--optimise", action="store_true",
                        help="write `optimise` records (one per cycle point) instead of `eval`")
    parser.add_argument("--no-hard-points", action="store_true", help="omit the hard points")
    parser.add_argument("-o", "--output", default="-", help="output file (default stdout)")
    args = parser.parse_args(argv)
    try:
        alphas = tuple(float(a) for a in args.alphas.split(","))
    except ValueError:
        parser.error(f"--alphas: expected numbers separated by commas, got {args.alphas!r}")
    if args.every < 1:
        parser.error("--every must be at least 1")
    records = []
    if args.cycle:
        try:
            samples = read_epa_cycle(args.cycle)
            records = (cycle_points(samples, args.every) if args.optimise
                       else cycle_records(samples, args.every, alphas))
        except (OSError, ValueError) as error:
            print(f"make_vector: {error}; give an EPA schedule file", file=sys.stderr)
            return 2
    if not args.no_hard_points:
        start = records[-1][0] + 1000000 if records else 0
        records += hard_point_records(start)
    comment = f"cycle {args.cycle}, every {args.every} s, alphas {alphas}" if args.cycle else ""
    if args.output == "-":
        write_vector(sys.stdout, records, comment)
    else:
        with open(args.output, "w", encoding="ascii") as out:
            write_vector(out, records, comment)
    return 0


if __name__ == "__main__":
    sys.exit(main())
