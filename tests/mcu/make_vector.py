#!/usr/bin/env python3
# Writes a vector for the vector runner (docs/mcu.md): `eval`/`optimise` records from an EPA
# drive cycle (mph x 0.45, backward differences, as Appendix B) or controller frames and steps.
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


# Road load of one driven wheel (Eq. 2.7) with Table 3-1 and Section 3.2's constants.
MASS_KG, WHEEL_RADIUS_M, WHEEL_INERTIA_KG_M2 = 1347.1, 0.305, 13.0
DRAG_COEFFICIENT, FRONTAL_AREA_M2, ROLLING_COEFFICIENT = 0.4, 2.0, 0.01
AIR_DENSITY_KG_M3, GRAVITY_M_S2 = 1.2041, 9.81
GEAR_UPSHIFT_M_S = (4.47, 8.49, 12.5, 17.5)  # Table 3-7
GEAR_RATIOS = (2.47, 1.87, 1.47, 1.00, 0.75)  # Table 3-7
DIFFERENTIAL_RATIO = 3.55  # Table 3-8
STEP_US = 10000  # the controller's 10 ms step (hhv::control::ControllerCalibration)


def wheel_torque_Nm(v, a):
    """Eq. 2.7 with ω = v/r (Eq. 2.6), one of the two driven wheels."""
    r = WHEEL_RADIUS_M
    omega, omega_dot = v / r, a / r
    return ((0.5 * MASS_KG * r * r + WHEEL_INERTIA_KG_M2) * omega_dot
            + 0.25 * AIR_DENSITY_KG_M3 * DRAG_COEFFICIENT * FRONTAL_AREA_M2 * r ** 3 * omega ** 2
            + 0.5 * MASS_KG * GRAVITY_M_S2 * r * ROLLING_COEFFICIENT)


def gear_for_speed(v):
    """Gear 1..5 of Table 3-7's shift schedule."""
    for gear, limit in enumerate(GEAR_UPSHIFT_M_S, start=1):
        if v <= limit:
            return gear
    return 5


def controller_records(samples, start_s, seconds, wheel_dropout_s=None, corrupt_at_s=None):
    """Frame and step records of a lockstep run over `seconds` of the schedule from `start_s`:
    each 10 ms step sends PLANT_SYNC, PLANT_WHEEL, PLANT_DEMAND, PLANT_ENGINE, PLANT_CVT
    (cantools + can_dbc/hhv.dbc, E2E-protected by hhv_trace.synth), then a `step`.
    `wheel_dropout_s` = (from, to): PLANT_WHEEL is not sent then (a timeout fault);
    `corrupt_at_s`: that step's PLANT_DEMAND has its CRC byte flipped (a CRC fault)."""
    import pathlib
    import cantools
    from hhv_trace import synth

    dbc = pathlib.Path(__file__).resolve().parents[2] / "can_dbc" / "hhv.dbc"
    db = cantools.database.load_file(str(dbc))
    times = [t for t, _ in samples]
    speeds = [mph * MPH_TO_M_S for _, mph in samples]
    n_steps = int(round(seconds * 1e6 / STEP_US))

    def speed_and_accel(t):
        i = max(1, min(len(times) - 1, next((k for k, tk in enumerate(times) if tk > t), len(times) - 1)))
        t0, t1, v0, v1 = times[i - 1], times[i], speeds[i - 1], speeds[i]
        a = (v1 - v0) / (t1 - t0)
        return max(0.0, v0 + a * (t - t0)), a

    def profile(k):
        t = start_s + k * STEP_US / 1e6
        v, a = speed_and_accel(t)
        gear = gear_for_speed(v)
        wheel = v / WHEEL_RADIUS_M
        rpm = min(5000.0, max(800.0, wheel * DIFFERENTIAL_RATIO * GEAR_RATIOS[gear - 1] * 30 / math.pi))
        torque = wheel_torque_Nm(v, a)
        return {
            "PLANT_WHEEL": {"RearWheelSpeed": wheel, "VehicleSpeed": v},
            "PLANT_DEMAND": {"WheelTorqueDemand": torque, "VehicleAccelDemand": a},
            "PLANT_ENGINE": {"EngineGear": gear, "EngineSpeed": rpm,
                             "EngineTorque": max(0.0, min(400.0, 2 * torque / 8.0)),
                             "FuelRate": 1.0},
            "PLANT_CVT": {"MotorSwashRatio": 0.0, "PumpSwashRatio": 0.0, "CvtPressure": 206.8},
        }

    records = []
    start_us = int(round(start_s * 1e6))
    for message in synth.steps(db, n_steps, profile, start_time_s=start_s):
        name = db.get_message_by_frame_id(message.arbitration_id).name
        t_us = int(round(message.timestamp * 1e6))
        k = (t_us - start_us) // STEP_US
        t_step_s = start_s + k * STEP_US / 1e6
        if name in ("ECU_COMMAND", "ECU_STATUS"):
            if name == "ECU_STATUS":  # the plant's frames of this step are in: step the ECU
                records.append(("step", start_us + k * STEP_US + 2500))
            continue
        if name == "PLANT_WHEEL" and wheel_dropout_s and wheel_dropout_s[0] <= t_step_s < wheel_dropout_s[1]:
            continue
        data = bytearray(message.data)
        if name == "PLANT_DEMAND" and corrupt_at_s is not None and abs(t_step_s - corrupt_at_s) < 5e-3:
            data[0] ^= 0xFF
        records.append(("frame", t_us, message.arbitration_id, bytes(data)))
    return records


def write_vector(out, records, comment=""):
    """Writes the header and the records: (t_us, v, a, alpha) as `eval`, (t_us, v, a) as
    `optimise`, ("frame", t_us, id, data) and ("step", t_us) as they are."""
    out.write("hhv-vector 1\n")
    if comment:
        out.write(f"# {comment}\n")
    out.write("# t_us eval v_m_s a_m_s2 alpha_m | t_us optimise v_m_s a_m_s2  (float32 hex)\n")
    for record in records:
        if record[0] == "step":
            out.write(f"{record[1]} step\n")
        elif record[0] == "frame":
            _, t_us, frame_id, data = record
            out.write(f"{t_us} frame {frame_id:03X}#{bytes(data).hex().upper()}\n")
        elif len(record) == 4:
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
    parser.add_argument("--controller", metavar="START_S,SECONDS",
                        help="write controller frames and steps for this window of the cycle")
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
            if args.controller:
                start_s, seconds = (float(x) for x in args.controller.split(","))
                records = controller_records(samples, start_s, seconds)
                args.no_hard_points = True
            elif args.optimise:
                records = cycle_points(samples, args.every)
            else:
                records = cycle_records(samples, args.every, alphas)
        except (OSError, ValueError) as error:
            print(f"make_vector: {error}; give an EPA schedule file", file=sys.stderr)
            return 2
    if not args.no_hard_points:
        start = records[-1][0] + 1000000 if records else 0
        hard = hard_point_records(start)
        records += [(t, v, a) for t, v, a, _ in hard] if args.optimise else hard
    if args.controller:
        comment = f"controller run: cycle {args.cycle}, window {args.controller} s"
    elif args.cycle:
        comment = f"cycle {args.cycle}, every {args.every} s, alphas {alphas}"
    else:
        comment = "hard points"
    if args.output == "-":
        write_vector(sys.stdout, records, comment)
    else:
        with open(args.output, "w", encoding="ascii") as out:
            write_vector(out, records, comment)
    return 0


if __name__ == "__main__":
    sys.exit(main())
