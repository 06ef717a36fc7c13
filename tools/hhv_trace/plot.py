# `hhv-trace plot LOG -o DIR`: the thesis' figures from the bus — speed against the cycle, alpha_hat_m
# (Figs. 4-2/4-6), efficiency (4-1/4-5), engine limits (4-3/4-7), BSFC points (3-6), the accumulator.
"""PNG figures of a decoded trace (matplotlib, Agg backend).

Each figure is made only if its signals are on the bus; plot_all() returns the files written and
the figures skipped (with why).
"""
from __future__ import annotations

from pathlib import Path
from typing import List, Optional, Tuple

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from hhv_trace import engine_map  # noqa: E402
from hhv_trace.errors import TraceError  # noqa: E402
from hhv_trace.trace import Trace  # noqa: E402

MPH_PER_M_S = 3600.0 / 1609.344
RPM_TO_RAD_S = engine_map.RPM_TO_RAD_S

plt.rcParams.update({
    "figure.figsize": (8.0, 4.2), "figure.dpi": 100, "savefig.dpi": 100,
    "axes.grid": True, "grid.alpha": 0.3, "axes.spines.top": False, "axes.spines.right": False,
    "font.size": 10, "axes.titlesize": 11, "legend.fontsize": 9, "legend.framealpha": 0.9,
})


def read_cycle(path: Path) -> Tuple[np.ndarray, np.ndarray]:
    """An EPA schedule (two header lines, then `seconds<TAB>mph`). Returns (t_s, v_m_s)."""
    t, v = [], []
    try:
        with open(path) as f:
            for line in f:
                parts = line.split()
                if len(parts) >= 2:
                    try:
                        t.append(float(parts[0]))
                        v.append(float(parts[1]) / MPH_PER_M_S)
                    except ValueError:
                        continue
    except OSError as exc:
        raise TraceError(f"{path}: cannot read the cycle ({exc.strerror}); give an EPA schedule file")
    if len(t) < 2:
        raise TraceError(f"{path}: no 'seconds<TAB>mph' rows; give an EPA schedule such as nycccol.txt")
    return np.asarray(t), np.asarray(v)


def _series(trace: Trace, msg: str, sig: str):
    mt = trace.get(msg)
    if mt is None or sig not in mt.values:
        return None
    return mt.t, mt.column(sig)


def _save(fig, out_dir: Path, name: str, written: List[Path]) -> None:
    path = out_dir / name
    fig.tight_layout()
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
    written.append(path)


def _title(trace: Trace, what: str) -> str:
    return f"{what} — {trace.path.name}"


def plot_speed(trace, out_dir, written, skipped, cycle=None):
    s = _series(trace, "PLANT_WHEEL", "VehicleSpeed")
    if s is None:
        skipped.append("speed.png: no PLANT_WHEEL.VehicleSpeed on the bus")
        return
    accel = _series(trace, "PLANT_DEMAND", "VehicleAccelDemand")
    rows = 2 if accel is not None else 1
    fig, axes = plt.subplots(rows, 1, sharex=True, figsize=(8.0, 4.8 if rows == 2 else 3.8),
                             gridspec_kw={"height_ratios": [2, 1]} if rows == 2 else None)
    ax = axes[0] if rows == 2 else axes
    if cycle is not None:
        ax.plot(cycle[0], cycle[1], color="0.6", lw=2.5, label="cycle target")
    ax.plot(s[0], s[1], color="C0", lw=1.2, label="vehicle speed (PLANT_WHEEL)")
    ax.set_ylabel("speed [m/s]")
    top = max(float(np.nanmax(s[1])), float(cycle[1].max()) if cycle is not None else 0.0)
    ax.set_ylim(min(0.0, float(np.nanmin(s[1]))) - 0.5, max(1.0, top) * 1.3)
    sec = ax.secondary_yaxis("right", functions=(lambda v: v * MPH_PER_M_S, lambda v: v / MPH_PER_M_S))
    sec.set_ylabel("[mph]")
    ax.legend(loc="upper center", ncol=2)
    ax.set_title(_title(trace, "Vehicle speed" + (" against the cycle" if cycle is not None else "")))
    if rows == 2:
        axes[1].plot(accel[0], accel[1], color="C2", lw=1.0)
        axes[1].set_ylabel("demanded accel.\n[m/s²]")
        axes[1].set_xlabel("time [s]")
    else:
        ax.set_xlabel("time [s]")
    _save(fig, out_dir, "speed.png", written)


def plot_alpha(trace, out_dir, written, skipped):
    cmd = _series(trace, "ECU_COMMAND", "CmdMotorDisplacement")
    meas = _series(trace, "PLANT_CVT", "MotorSwashRatio")
    if cmd is None and meas is None:
        skipped.append("alpha.png: no ECU_COMMAND or PLANT_CVT on the bus")
        return
    fig, ax = plt.subplots(figsize=(8.0, 3.8))
    if meas is not None:
        ax.plot(meas[0], meas[1], color="0.6", lw=2.0, label=r"measured $\hat\alpha_m$ (PLANT_CVT)")
    if cmd is not None:
        ax.plot(cmd[0], cmd[1], color="C1", lw=1.0, label=r"commanded $\hat\alpha_m$ (ECU_COMMAND)")
    lows = [float(np.nanmin(x[1])) for x in (cmd, meas) if x is not None and x[1].size]
    if lows and min(lows) < -0.005:  # the accumulator mode's signed command: -1 .. 1
        ax.set_ylim(-1.15, 1.3)
        ax.set_yticks([-1.0, -0.5, 0, 0.5, 1.0])
        ax.axhline(0.0, color="k", lw=0.6)
    else:
        ax.set_ylim(-0.05, 1.3)
        ax.set_yticks([0, 0.2, 0.4, 0.6, 0.8, 1.0])
    ax.set_xlabel("time [s]")
    ax.set_ylabel(r"motor displacement $\hat\alpha_m$ [–]")
    ax.set_title(_title(trace, r"CVT control input $\hat\alpha_m$ (cf. thesis Figs. 4-2, 4-6)"))
    ax.legend(loc="upper center", ncol=2)
    _save(fig, out_dir, "alpha.png", written)


def plot_efficiency(trace, out_dir, written, skipped):
    hyb = _series(trace, "ECU_STATUS", "PredEffOverall")
    conv = _series(trace, "ECU_STATUS", "PredEffConventional")
    if hyb is None:
        skipped.append("efficiency.png: no ECU_STATUS.PredEffOverall on the bus")
        return
    fig, ax = plt.subplots(figsize=(8.0, 3.8))
    if conv is not None:
        ax.plot(conv[0], conv[1], color="0.4", lw=1.4, ls="--", label="conventional vehicle", zorder=3)
    ax.plot(hyb[0], hyb[1], color="C3", lw=1.0, label="hybrid at the commanded point (Eq. 2.54)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("predicted vehicle efficiency [%]")
    top = max(float(np.nanmax(hyb[1])), float(np.nanmax(conv[1])) if conv is not None else 0.0)
    ax.set_ylim(0, max(5.0, top * 1.35))
    ax.set_title(_title(trace, "Vehicle efficiency, ECU_STATUS (cf. thesis Figs. 4-1, 4-5)"))
    ax.legend(loc="upper center", ncol=2)
    _save(fig, out_dir, "efficiency.png", written)


def plot_constraints(trace, out_dir, written, skipped):
    spd = _series(trace, "PLANT_ENGINE", "EngineSpeed")
    trq = _series(trace, "PLANT_ENGINE", "EngineTorque")
    if spd is None or trq is None:
        skipped.append("constraints.png: no PLANT_ENGINE speed and torque on the bus")
        return
    t, rpm = spd
    wot = engine_map.wot_torque_Nm(rpm * RPM_TO_RAD_S)
    fig, (a1, a2) = plt.subplots(2, 1, sharex=True, figsize=(8.0, 5.0))
    a1.plot(t, wot, color="k", lw=1.0, ls="--", label="WOT limit at this speed (Eq. 2.49)")
    a1.plot(trq[0], trq[1], color="C0", lw=1.0, label="engine torque (PLANT_ENGINE)")
    a1.set_ylabel("torque [N·m]")
    a1.set_ylim(min(0.0, float(np.nanmin(trq[1]))) - 10, float(np.nanmax(wot)) * 1.35)
    a1.legend(loc="upper center", ncol=2)
    a1.set_title(_title(trace, "Engine constraints (cf. thesis Figs. 4-3, 4-7)"))
    a2.axhline(engine_map.MIN_SPEED_RAD_S / RPM_TO_RAD_S, color="k", ls="--", lw=1.0)
    a2.axhline(engine_map.MAX_SPEED_RAD_S / RPM_TO_RAD_S, color="k", ls="--", lw=1.0,
               label="speed limits (Eq. 2.50)")
    a2.plot(t, rpm, color="C1", lw=1.0, label="engine speed")
    a2.set_ylabel("engine speed [rpm]")
    a2.set_xlabel("time [s]")
    a2.set_ylim(0, 6800)
    a2.legend(loc="upper center", ncol=2)
    _save(fig, out_dir, "constraints.png", written)


def plot_bsfc(trace, out_dir, written, skipped):
    spd = _series(trace, "PLANT_ENGINE", "EngineSpeed")
    trq = _series(trace, "PLANT_ENGINE", "EngineTorque")
    if spd is None or trq is None:
        skipped.append("bsfc.png: no PLANT_ENGINE speed and torque on the bus")
        return
    rpm_lo, rpm_hi = 1000.0, 5000.0
    rpm = np.linspace(rpm_lo, rpm_hi, 300)
    w = rpm * RPM_TO_RAD_S
    wot = engine_map.wot_torque_Nm(w)
    tq = np.linspace(0.0, float(wot.max()) * 1.05, 300)
    W, T = np.meshgrid(w, tq)
    B = engine_map.bsfc_g_per_kWh(W, T)
    B = np.where(T <= engine_map.wot_torque_Nm(W), B, np.nan)  # only below the WOT line
    fig, ax = plt.subplots(figsize=(8.0, 5.4))
    levels = [240, 245, 250, 260, 275, 300, 350, 400, 500]
    cs = ax.contour(rpm, tq, B, levels=levels, colors="0.45", linewidths=0.8)
    ax.clabel(cs, fmt="%d", fontsize=8)
    ax.plot(rpm, wot, color="k", lw=2.0, label="WOT line, Eq. 2.49")
    er, et = spd[1], trq[1]
    n = min(er.size, et.size)
    er, et = er[:n], et[:n]
    if n:  # one dot per distinct point on the bus' resolution: same picture, small file
        er, et = np.unique(np.round(np.stack([er, et], axis=1), 1), axis=0).T
    ax.scatter(er, et, s=10, color="C3", alpha=0.4, edgecolors="none",
               label=f"operating points ({n} samples)")
    ax.plot([], [], color="0.45", lw=0.8, label="BSFC isolines, g/kWh (Eqs. 3.1–3.2)")
    ax.set_xlim(800, rpm_hi + 200)
    ax.set_ylim(min(0.0, float(np.nanmin(et)) if n else 0.0) - 5, float(wot.max()) * 1.12)
    ax.set_xlabel("engine speed [rpm]")
    ax.set_ylabel("engine torque [N·m]")
    ax.set_title(_title(trace, "Engine operating points on the scaled BSFC map (cf. thesis Fig. 3-6)"))
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=3, markerscale=2.0, frameon=False)
    _save(fig, out_dir, "bsfc.png", written)


def _spans(t: np.ndarray, on: np.ndarray, hold: np.ndarray):
    """(start, end) time intervals in which `on` holds, each sample lasting its hold."""
    spans, start = [], None
    for ti, oi, hi in zip(t, on, hold):
        if oi and start is None:
            start = ti
        if not oi and start is not None:
            spans.append((start, ti))
            start = None
    if start is not None:
        spans.append((start, float(t[-1] + hold[-1])))
    return spans


def plot_accumulator(trace, out_dir, written, skipped):
    """The accumulator mode: SOC and pressure (PLANT_ACCUM), EnergyMode (ECU_ENERGY), the signed
    command with the engine-stop command shaded (ECU_COMMAND)."""
    soc = _series(trace, "PLANT_ACCUM", "AccumSoc")
    pressure = _series(trace, "PLANT_ACCUM", "AccumPressure")
    mode = _series(trace, "ECU_ENERGY", "EnergyMode")
    if soc is None and mode is None:
        skipped.append("accumulator.png: no PLANT_ACCUM or ECU_ENERGY on the bus "
                       "(sent only in the accumulator mode, hhv run --accumulator)")
        return
    cmd = _series(trace, "ECU_COMMAND", "CmdMotorDisplacement")
    fig, (a1, a2, a3) = plt.subplots(3, 1, sharex=True, figsize=(8.0, 6.6),
                                     gridspec_kw={"height_ratios": [2, 1.3, 1.5]})
    if soc is not None:
        a1.plot(soc[0], soc[1], color="C0", lw=1.3, label="state of charge (AccumSoc)")
        a1.set_ylim(-0.02, 1.02)
        r = a1.twinx()
        r.spines["right"].set_visible(True)
        r.plot(pressure[0], pressure[1], color="C3", lw=1.0, label="pressure (AccumPressure)")
        r.set_ylabel("pressure [bar]", color="C3")
        lo, hi = float(np.nanmin(pressure[1])), float(np.nanmax(pressure[1]))
        pad = max(5.0, 0.1 * (hi - lo))
        r.set_ylim(lo - pad, hi + pad)
        lines = a1.get_lines() + r.get_lines()
        a1.legend(lines, [ln.get_label() for ln in lines], loc="upper center", ncol=2)
    else:
        a1.text(0.5, 0.5, "no PLANT_ACCUM on the bus", transform=a1.transAxes, ha="center")
    a1.set_ylabel("SOC [–]", color="C0")
    a1.set_title(_title(trace, "Accumulator: state of charge, pressure, energy management"))
    choices = trace.db.get_message_by_name("ECU_ENERGY").get_signal_by_name("EnergyMode").choices or {}
    if mode is not None:
        a2.step(mode[0], mode[1], where="post", color="C2", lw=1.0)
    a2.set_yticks(sorted(choices))
    a2.set_yticklabels([str(choices[k]) for k in sorted(choices)], fontsize=7)
    a2.set_ylim(min(choices, default=0) - 0.5, max(choices, default=6) + 0.5)
    a2.set_ylabel("EnergyMode")
    stop = trace.get("ECU_COMMAND")
    if stop is not None and "CmdEngineStop" in stop.values:
        for i, (t0, t1) in enumerate(_spans(stop.t, stop.column("CmdEngineStop") > 0.5, stop.hold_s)):
            a3.axvspan(t0, t1, color="0.85", lw=0, label="engine stop commanded" if i == 0 else None)
    if cmd is not None:
        a3.plot(cmd[0], cmd[1], color="C1", lw=1.0, label=r"commanded $\hat\alpha_m$ (ECU_COMMAND)")
    a3.axhline(0.0, color="k", lw=0.6)
    a3.set_ylim(-1.15, 1.35)
    a3.set_yticks([-1.0, -0.5, 0, 0.5, 1.0])
    a3.set_ylabel(r"$\hat\alpha_m$ [–]")
    a3.set_xlabel("time [s]")
    if a3.get_legend_handles_labels()[0]:
        a3.legend(loc="upper center", ncol=2)
    _save(fig, out_dir, "accumulator.png", written)


def plot_all(trace: Trace, out_dir: Path, cycle_path: Optional[Path] = None):
    """Writes every figure whose data is on the bus into `out_dir`. Returns (written, skipped)."""
    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise TraceError(f"{out_dir}: exists and is not a folder; pass -o with a folder for the PNGs")
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise TraceError(f"{out_dir}: cannot create the output folder ({exc.strerror})")
    cycle = read_cycle(cycle_path) if cycle_path is not None else None
    written: List[Path] = []
    skipped: List[str] = []
    plot_speed(trace, out_dir, written, skipped, cycle)
    plot_alpha(trace, out_dir, written, skipped)
    plot_efficiency(trace, out_dir, written, skipped)
    plot_constraints(trace, out_dir, written, skipped)
    plot_bsfc(trace, out_dir, written, skipped)
    plot_accumulator(trace, out_dir, written, skipped)
    return written, skipped
