# `hhv-trace decode LOG [-o CSV]`: the trace's physical values as CSV, one column per signal
# (wide, sample-and-hold, one row per accepted frame) or one row per signal value (--long).
"""CSV export of decoded signals.

Wide format (default): columns `time_s` (the trace's time base), `log_timestamp_s`, `message`,
then one column per DBC signal named MESSAGE.Signal, in DBC order. There is one row per accepted
frame (DLC 8, good CRC); each column holds its last decoded value (sample-and-hold), empty until
its message first arrives. Enumerated signals are written by their VAL_ name.
Long format (--long): columns time_s, log_timestamp_s, message, signal, value, unit; one row per
decoded signal value.
"""
from __future__ import annotations

import csv
import heapq
import sys
from typing import TextIO

from hhv_trace.trace import Trace


def _rows(trace: Trace):
    """(log ts, time, message name, sample index) for every accepted sample, in log order."""
    def stream(name, mt):
        for i in range(mt.samples):
            yield mt.sample_seq[i], mt.sample_log_s[i], float(mt.t[i]), name, i

    streams = [stream(name, mt) for name, mt in trace.messages.items() if mt.samples]
    # in the log's own order, whatever its timestamps say
    return (r[1:] for r in heapq.merge(*streams, key=lambda r: r[0]))


def _fmt(trace: Trace, msg_name: str, sig, value: float) -> str:
    if sig.choices and int(value) in sig.choices:
        return str(sig.choices[int(value)])
    if sig.is_float or sig.scale != int(sig.scale) or sig.offset != int(sig.offset):
        return f"{value:.6g}"
    return str(int(value))


def write_csv(trace: Trace, out: TextIO, long: bool = False) -> int:
    """Writes the CSV to `out`. Returns the number of data rows."""
    w = csv.writer(out, lineterminator="\n")
    dbc_msgs = [m for m in sorted(trace.db.messages, key=lambda m: m.frame_id) if trace.get(m.name)]
    n = 0
    if long:
        w.writerow(["time_s", "log_timestamp_s", "message", "signal", "value", "unit"])
        for ts, t, name, i in _rows(trace):
            m = trace.db.get_message_by_name(name)
            mt = trace.messages[name]
            for sig in m.signals:
                if sig.name in mt.values:
                    w.writerow([f"{t:.6f}", f"{ts:.6f}", name, sig.name,
                                _fmt(trace, name, sig, mt.values[sig.name][i]), sig.unit or ""])
                    n += 1
        return n
    columns = [(m, s) for m in dbc_msgs for s in m.signals]
    index = {(m.name, s.name): k for k, (m, s) in enumerate(columns)}
    w.writerow(["time_s", "log_timestamp_s", "message"] + [f"{m.name}.{s.name}" for m, s in columns])
    current = [""] * len(columns)
    for ts, t, name, i in _rows(trace):
        m = trace.db.get_message_by_name(name)
        mt = trace.messages[name]
        for sig in m.signals:
            if sig.name in mt.values:
                current[index[(name, sig.name)]] = _fmt(trace, name, sig, mt.values[sig.name][i])
        w.writerow([f"{t:.6f}", f"{ts:.6f}", name] + current)
        n += 1
    return n


def decode_to(trace: Trace, path, long: bool = False) -> int:
    """Writes the CSV to `path` ('-' or None: stdout). Returns the number of rows."""
    if path in (None, "-"):
        return write_csv(trace, sys.stdout, long)
    with open(path, "w", newline="") as f:
        return write_csv(trace, f, long)
