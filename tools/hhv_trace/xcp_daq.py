# XCP on CAN in a trace: the master's commands replayed to rebuild the DAQ lists, then every DAQ
# DTO decoded into named values with the A2L's MEASUREMENTs (the ECU's internals beside the bus).
"""Decoding the XCP traffic of a recorded trace (docs/xcp.md, docs/trace-tool.md).

XCP on CAN carries one command (CRO, master → slave) in flight at a time and one answer (DTO,
slave → master: PID 0xFF positive, 0xFE error). The DAQ layout is not in the A2L: the master
builds it at run time with FREE_DAQ, ALLOC_DAQ/ODT/ODT_ENTRY, SET_DAQ_PTR and WRITE_DAQ, and
START_STOP_DAQ_LIST's answer gives each list's first PID. So the decoder replays those commands,
each taking effect when its positive answer follows, and decodes every DAQ DTO (PID < 0xFC =
absolute ODT number) by the entries written into that ODT. Values are named and typed by the
A2L's MEASUREMENTs whose address and size lie inside an entry; bytes that no measurement covers
are reported raw as `0xADDRESS[size]`.

Bytes are Intel order, address granularity byte, no timestamps in DTOs (this slave's mode): a
DTO's time is its log timestamp.
"""
from __future__ import annotations

import contextlib
import io
import os
import struct
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, List, Optional, Tuple

from hhv_trace.errors import TraceError

# ASAM MCD-1 XCP command codes this decoder follows (the rest are only counted by name).
COMMAND_NAMES = {
    0xFF: "CONNECT", 0xFE: "DISCONNECT", 0xFD: "GET_STATUS", 0xFC: "SYNCH",
    0xFB: "GET_COMM_MODE_INFO", 0xFA: "GET_ID", 0xF6: "SET_MTA", 0xF5: "UPLOAD",
    0xF4: "SHORT_UPLOAD", 0xF3: "BUILD_CHECKSUM", 0xF0: "DOWNLOAD", 0xE2: "SET_DAQ_PTR",
    0xE1: "WRITE_DAQ", 0xE0: "SET_DAQ_LIST_MODE", 0xDE: "START_STOP_DAQ_LIST",
    0xDD: "START_STOP_SYNCH", 0xDA: "GET_DAQ_PROCESSOR_INFO", 0xD6: "FREE_DAQ",
    0xD5: "ALLOC_DAQ", 0xD4: "ALLOC_ODT", 0xD3: "ALLOC_ODT_ENTRY",
}
ERROR_NAMES = {
    0x00: "ERR_CMD_SYNCH", 0x10: "ERR_CMD_BUSY", 0x11: "ERR_DAQ_ACTIVE", 0x20: "ERR_CMD_UNKNOWN",
    0x21: "ERR_CMD_SYNTAX", 0x22: "ERR_OUT_OF_RANGE", 0x23: "ERR_WRITE_PROTECTED",
    0x24: "ERR_ACCESS_DENIED", 0x25: "ERR_ACCESS_LOCKED", 0x26: "ERR_PAGE_NOT_VALID",
    0x27: "ERR_MODE_NOT_VALID", 0x28: "ERR_SEGMENT_NOT_VALID", 0x29: "ERR_SEQUENCE",
    0x2A: "ERR_DAQ_CONFIG", 0x30: "ERR_MEMORY_OVERFLOW", 0x31: "ERR_GENERIC", 0x32: "ERR_VERIFY",
}
PID_RESPONSE, PID_ERROR, PID_FIRST_NON_DAQ = 0xFF, 0xFE, 0xFC

# A2L datatype → struct format (Intel byte order).
A2L_FORMATS = {"UBYTE": "<B", "SBYTE": "<b", "UWORD": "<H", "SWORD": "<h", "ULONG": "<I",
               "SLONG": "<i", "A_UINT64": "<Q", "A_INT64": "<q", "FLOAT32_IEEE": "<f",
               "FLOAT64_IEEE": "<d"}


@dataclass(frozen=True)
class Measurement:
    """One A2L MEASUREMENT: where it lives and how its bytes read."""

    name: str
    address: int
    datatype: str

    @property
    def size(self) -> int:
        return struct.calcsize(A2L_FORMATS[self.datatype])


@contextlib.contextmanager
def _quiet():
    """Sends what is written to file descriptors 1 and 2 meanwhile to /dev/null."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        os.dup2(null, 2)
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, null):
            os.close(fd)


def load_a2l_measurements(path: Path) -> List[Measurement]:
    """The MEASUREMENTs of the A2L at `path`, read with pya2ldb (the A2L parser from PyPI) into
    an in-memory database, so nothing is written beside the A2L (about 5 s for hhv's A2L).
    Raises TraceError (one line) when the file is missing, is not an A2L or pya2ldb is absent."""
    if not path.is_file():
        raise TraceError(f"{path}: no such A2L file (write one with 'build/bin/hhv a2l -o FILE')")
    try:
        import pya2l
        from pya2l import model
    except ImportError:
        raise TraceError("decoding DAQ with an A2L needs pya2ldb: run tools/setup.sh "
                         "(tools/requirements.txt pins it)") from None
    try:
        with _quiet():  # pya2l logs its progress to stdout and its parser's warnings to fd 2
            session = pya2l.import_a2l(str(path), in_memory=True, encoding="latin-1",
                                       loglevel="ERROR", progress_bar=False)
            rows = session.query(model.Measurement).all()
            out = [Measurement(m.name, int(m.ecu_address.address), m.datatype)
                   for m in rows if m.ecu_address is not None and m.datatype in A2L_FORMATS]
    except Exception as exc:  # pya2l raises its own kinds for a file that is not an A2L
        raise TraceError(f"{path}: not a readable A2L ({type(exc).__name__}: "
                         f"{str(exc).splitlines()[0] if str(exc) else 'no detail'})") from None
    if not out:
        raise TraceError(f"{path}: the A2L has no MEASUREMENT with an ECU_ADDRESS")
    return sorted(out, key=lambda m: m.address)


@dataclass
class Entry:
    """One ODT entry as WRITE_DAQ set it: `size` bytes from `address`."""

    address: int
    size: int


@dataclass
class XcpDaq:
    """What a trace's XCP traffic says: commands, refusals, the DAQ layout and its samples."""

    commands: Dict[str, int] = field(default_factory=dict)   # by name, every CRO frame
    refused: Dict[str, int] = field(default_factory=dict)    # "COMMAND: ERR_..." → count
    unanswered: int = 0        # commands followed by another command before any answer
    layout: Dict[int, List[Entry]] = field(default_factory=dict)  # absolute ODT (PID) → entries
    # of every list started in the trace (the latest start's, when a PID was reused)
    dtos: int = 0              # DAQ DTOs seen
    unknown_pid_dtos: int = 0  # DAQ DTOs whose PID no started list has
    short_dtos: int = 0        # DAQ DTOs shorter than their ODT
    columns: List[str] = field(default_factory=list)   # value names, in layout order
    samples: List[Tuple[float, int, Dict[str, float]]] = field(default_factory=list)
    # (log time s, PID, values) per DAQ DTO


class _Replay:
    """The slave's DAQ tables as the master's commands build them."""

    def __init__(self):
        self.odts_per_list: Dict[int, List[List[Optional[Entry]]]] = {}
        self.pointer: Optional[Tuple[int, int, int]] = None
        self.first_pid: Dict[int, int] = {}  # list → FIRST_PID of its start

    def apply(self, cro: bytes, answer: bytes) -> None:
        """Applies the command `cro` that the slave answered positively with `answer`."""
        code = cro[0]
        u16 = lambda at: struct.unpack_from("<H", cro, at)[0] if len(cro) >= at + 2 else 0
        if code in (0xD6, 0xFE, 0xFF):  # FREE_DAQ, DISCONNECT, CONNECT: no lists afterwards
            self.odts_per_list, self.pointer, self.first_pid = {}, None, {}
        elif code == 0xD5 and len(cro) >= 4:  # ALLOC_DAQ count
            self.odts_per_list = {i: [] for i in range(u16(2))}
        elif code == 0xD4 and len(cro) >= 5:  # ALLOC_ODT list, count
            self.odts_per_list.setdefault(u16(2), []).extend([] for _ in range(cro[4]))
        elif code == 0xD3 and len(cro) >= 6:  # ALLOC_ODT_ENTRY list, odt, count
            odts = self.odts_per_list.get(u16(2), [])
            if cro[4] < len(odts):
                odts[cro[4]].extend([None] * cro[5])
        elif code == 0xE2 and len(cro) >= 6:  # SET_DAQ_PTR list, odt, entry
            self.pointer = (u16(2), cro[4], cro[5])
        elif code == 0xE1 and len(cro) >= 8 and self.pointer is not None:  # WRITE_DAQ
            daq, odt, entry = self.pointer
            entries = self.odts_per_list.get(daq, [])
            if odt < len(entries) and entry < len(entries[odt]):
                entries[odt][entry] = Entry(struct.unpack_from("<I", cro, 4)[0], cro[2])
            self.pointer = (daq, odt, entry + 1)
        elif code == 0xDE and len(cro) >= 4 and len(answer) >= 2:  # START_STOP_DAQ_LIST
            if cro[1] in (1, 2):  # start or select: the answer's FIRST_PID
                self.first_pid[u16(2)] = answer[1]

    def layout(self) -> Dict[int, List[Entry]]:
        """Absolute ODT number → its written entries, for every started (or selected) list."""
        out: Dict[int, List[Entry]] = {}
        for daq, pid in self.first_pid.items():
            for k, entries in enumerate(self.odts_per_list.get(daq, [])):
                out[pid + k] = [e for e in entries if e is not None]
        return out


def _value_names(entry: Entry, measurements: List[Measurement]):
    """[(name, offset in the entry, struct format)] for the measurements wholly inside `entry`;
    a raw little-endian integer of the whole entry when none is."""
    inside = [m for m in measurements
              if entry.address <= m.address and m.address + m.size <= entry.address + entry.size]
    if inside:
        return [(m.name, m.address - entry.address, A2L_FORMATS[m.datatype]) for m in inside]
    raw = {1: "<B", 2: "<H", 4: "<I", 8: "<Q"}.get(entry.size)
    return [(f"0x{entry.address:08X}[{entry.size}]", 0, raw or f"{entry.size}s")]


def decode_xcp(frames, cro_id: int, dto_id: int,
               measurements: Optional[List[Measurement]] = None) -> XcpDaq:
    """Decodes `frames`, an iterable of (log time s, CAN ID, payload bytes) in log order, of which
    those with `cro_id` and `dto_id` are XCP. Returns the XcpDaq. Cost: O(frames)."""
    measurements = measurements or []
    out = XcpDaq()
    replay = _Replay()
    pending: Optional[bytes] = None
    current: Dict[int, List[Entry]] = {}  # the lists started now
    decoders: Dict[int, list] = {}
    for ts, can_id, data in frames:
        if not data:
            continue
        if can_id == cro_id:
            name = COMMAND_NAMES.get(data[0], f"0x{data[0]:02X}")
            out.commands[name] = out.commands.get(name, 0) + 1
            if pending is not None:
                out.unanswered += 1
            pending = data
        elif can_id == dto_id:
            pid = data[0]
            if pid >= PID_FIRST_NON_DAQ:
                if pid == PID_RESPONSE and pending is not None:
                    replay.apply(pending, data)
                    if pending[0] in (0xDE, 0xD6, 0xFE, 0xFF):  # lists started or freed
                        current, decoders = replay.layout(), {}
                        out.layout.update(current)
                elif pid == PID_ERROR and pending is not None:
                    key = (f"{COMMAND_NAMES.get(pending[0], f'0x{pending[0]:02X}')}: "
                           f"{ERROR_NAMES.get(data[1] if len(data) > 1 else -1, 'unknown error')}")
                    out.refused[key] = out.refused.get(key, 0) + 1
                pending = None
                continue
            out.dtos += 1
            entries = current.get(pid)
            if entries is None:
                out.unknown_pid_dtos += 1
                continue
            if pid not in decoders:
                decoders[pid] = [(e, _value_names(e, measurements)) for e in entries]
                for _, names in decoders[pid]:
                    for n, _, _ in names:
                        if n not in out.columns:
                            out.columns.append(n)
            values: Dict[str, float] = {}
            at = 1
            complete = True
            for e, names in decoders[pid]:
                chunk = data[at:at + e.size]
                if len(chunk) < e.size:
                    complete = False
                    break
                for n, offset, fmt in names:
                    v = struct.unpack_from(fmt, chunk, offset)[0]
                    values[n] = v if not isinstance(v, bytes) else int.from_bytes(v, "little")
                at += e.size
            if not complete:
                out.short_dtos += 1
                continue
            out.samples.append((ts, pid, values))
    return out


def summarize_xcp(x: XcpDaq) -> dict:
    """The XCP part of a trace summary: commands, refusals, the DAQ layout, each value's count,
    first, last, min and max. Cost: O(samples × values)."""
    per_value: Dict[str, list] = {}
    for _, _, values in x.samples:
        for n, v in values.items():
            per_value.setdefault(n, []).append(v)
    return {
        "commands": dict(sorted(x.commands.items())),
        "refused": dict(sorted(x.refused.items())),
        "unanswered": x.unanswered,
        "daq_odts": {str(pid): [{"address": f"0x{e.address:08X}", "size": e.size} for e in entries]
                     for pid, entries in sorted(x.layout.items())},
        "daq_dtos": x.dtos,
        "unknown_pid_dtos": x.unknown_pid_dtos,
        "short_dtos": x.short_dtos,
        "values": {n: {"samples": len(v), "first": v[0], "last": v[-1], "min": min(v),
                       "max": max(v)} for n, v in per_value.items()},
    }


def write_csv(trace, measurements, output: str) -> int:
    """Writes one CSV row per DAQ DTO of `trace` (log time from the first frame, PID, then every
    value column, empty where that ODT does not carry it) to `output` ("-": stdout). Returns the
    rows written; raises TraceError when the trace has no XCP DAQ."""
    import csv
    import sys

    if len(trace.xcp_ids) < 2:
        raise TraceError(f"{trace.path}: the DBC ({trace.dbc_path}) has no XCP_CRO/XCP_DTO messages")
    x = decode_xcp(trace.xcp_frames, trace.xcp_ids["cro"], trace.xcp_ids["dto"], measurements)
    if not x.samples:
        why = ("no XCP frames" if not trace.xcp_frames else
               f"{sum(x.commands.values())} XCP commands but no DAQ DTO of a list started in it")
        raise TraceError(f"{trace.path}: no DAQ to decode ({why}); record the trace from before "
                         "the master sets DAQ up")
    t0 = trace.first_log_s or 0.0
    out = sys.stdout if output == "-" else open(output, "w", newline="")
    try:
        w = csv.writer(out)
        w.writerow(["log_time_s", "pid", *x.columns])
        for ts, pid, values in x.samples:
            w.writerow([f"{ts - t0:.6f}", pid, *("" if values.get(c) is None else f"{values[c]:.9g}"
                                                   for c in x.columns)])
    finally:
        if out is not sys.stdout:
            out.close()
    return len(x.samples)
