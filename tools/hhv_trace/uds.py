# UDS (ISO 14229-1) over ISO-TP (ISO 15765-2) in a trace: the tester's and the ECU's frames
# reassembled, requests paired with responses, services and NRCs named, the DTCs 0x19 reported.
"""Passive UDS decoding of a CAN trace (docs/uds.md).

The frames of UDS_PHYS_REQ (0x7E0), UDS_FUNC_REQ (0x7DF) and UDS_PHYS_RSP (0x7E8) are cut into
ISO-TP PDUs by can-isotp (`isotp.protocol.PDU`) and reassembled per ID here (a passive listener
cannot use can-isotp's TransportLayer, which answers flow control itself). Each whole message is
then a udsoncan `Request` or `Response` (`udsoncan.Response.from_payload`), which names the
service and the NRC; positive 0x19 responses are interpreted by udsoncan's ReadDTCInformation
(DTC numbers, status bits, snapshot records).

Pairing: a tester has one request at a time per addressing (ISO 14229-1), so a new request
closes the one before it on the same ID as unanswered (suppressPosRsp, a functional request with
nothing to say, a response lost or never sent), and a response belongs to the latest open
request of its service; 0x78 responsePending keeps that request open. A lossy trace (a
recorder that dropped frames) thus pairs what it can and counts the rest.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

PHYS_REQ, FUNC_REQ, PHYS_RSP = 0x7E0, 0x7DF, 0x7E8
DBC_NAMES = {"UDS_PHYS_REQ": "physical", "UDS_FUNC_REQ": "functional", "UDS_PHYS_RSP": "response"}
MAX_TRANSACTIONS_KEPT = 10000  # the decoded list is capped; the counts are not
RESPONSE_PENDING = 0x78
# The server's snapshot record DID (docs/uds.md): 0xFD10, 34 bytes.
SNAPSHOT_DIDS = {0xFD10: 34}
STATUS_BITS = ("testFailed", "testFailedThisOperationCycle", "pendingDTC", "confirmedDTC",
               "testNotCompletedSinceLastClear", "testFailedSinceLastClear",
               "testNotCompletedThisOperationCycle", "warningIndicatorRequested")


def status_bits(byte: int) -> List[str]:
    """The ISO 14229-1 D.2 names of the bits set in a DTC status byte."""
    return [name for i, name in enumerate(STATUS_BITS) if byte & (1 << i)]


def ids_from_dbc(db) -> Dict[str, int]:
    """{'physical', 'functional', 'response'} -> CAN ID from the DBC's UDS messages, falling back
    to 0x7E0, 0x7DF, 0x7E8 for those it lacks."""
    ids = {"physical": PHYS_REQ, "functional": FUNC_REQ, "response": PHYS_RSP}
    for m in getattr(db, "messages", []):
        if m.name in DBC_NAMES:
            ids[DBC_NAMES[m.name]] = m.frame_id
    return ids


@dataclass
class Message:
    """One reassembled ISO-TP message."""

    channel: str          # physical | functional | response
    start_s: float        # log time of its SF or FF
    end_s: float          # log time of its last frame
    payload: bytes
    frames: int


class _Reassembler:
    """ISO-TP reception of one CAN ID, as a passive listener: SF, FF + CFs; FC frames counted."""

    def __init__(self, channel: str, errors: Dict[str, int]):
        self.channel = channel
        self.errors = errors
        self.buffer = bytearray()
        self.length = 0
        self.seq = 0
        self.start_s = 0.0
        self.frames = 0
        self.flow_control = 0
        self.active = False

    def _error(self, what: str) -> None:
        self.errors[what] = self.errors.get(what, 0) + 1

    def feed(self, ts: float, data: bytes) -> Optional[Message]:
        import isotp
        from isotp.protocol import PDU

        try:
            pdu = PDU(isotp.CanMessage(arbitration_id=0, dlc=len(data), data=bytearray(data)))
        except ValueError:
            self._error("malformed_frames")
            return None
        if pdu.type == PDU.Type.FLOW_CONTROL:
            self.flow_control += 1
            if pdu.flow_status == PDU.FlowStatus.Overflow:
                self._error("flow_control_overflow")
            return None
        if pdu.type == PDU.Type.SINGLE_FRAME:
            if self.active:
                self._error("interrupted_messages")
                self.active = False
            return Message(self.channel, ts, ts, bytes(pdu.data), 1)
        if pdu.type == PDU.Type.FIRST_FRAME:
            if self.active:
                self._error("interrupted_messages")
            self.active = True
            self.buffer = bytearray(pdu.data)
            self.length = pdu.length
            self.seq = 1
            self.start_s = ts
            self.frames = 1
            return None
        # consecutive frame
        if not self.active:
            self._error("unexpected_consecutive_frames")
            return None
        if pdu.seqnum != self.seq:
            self._error("wrong_sequence_numbers")
            self.active = False
            return None
        self.seq = (self.seq + 1) & 0x0F
        self.frames += 1
        self.buffer += pdu.data
        if len(self.buffer) < self.length:
            return None
        self.active = False
        return Message(self.channel, self.start_s, ts, bytes(self.buffer[:self.length]), self.frames)


@dataclass
class Transaction:
    """A request and what answered it."""

    start_s: float
    addressing: str                  # physical | functional
    request: bytes
    service: str
    sid: int
    response: Optional[bytes] = None
    response_s: Optional[float] = None
    positive: Optional[bool] = None
    nrc: Optional[int] = None
    nrc_name: Optional[str] = None
    pending: int = 0                 # 0x78 responsePending answers before the final one
    dtcs: List[dict] = field(default_factory=list)

    def as_dict(self, t0: float = 0.0) -> dict:
        """The transaction as JSON-ready fields, its time relative to the log time `t0`."""
        return {"t_s": self.start_s - t0, "addressing": self.addressing, "service": self.service,
                "sid": f"0x{self.sid:02X}", "request": self.request.hex(),
                "response": None if self.response is None else self.response.hex(),
                "response_time_ms": None if self.response_s is None
                else (self.response_s - self.start_s) * 1e3,
                "positive": self.positive, "nrc": None if self.nrc is None else f"0x{self.nrc:02X}",
                "nrc_name": self.nrc_name, "pending": self.pending, "dtcs": self.dtcs}


def _service_name(sid: int) -> str:
    from udsoncan.BaseService import BaseService

    cls = BaseService.from_request_id(sid)
    return cls.get_name() if cls is not None else f"unknown service 0x{sid:02X}"


def _nrc_name(code: int) -> str:
    from udsoncan import Response

    name = Response.Code.get_name(code)
    return name if name else f"NRC 0x{code:02X}"


def _dtcs_of(transaction: Transaction, response) -> List[dict]:
    """The DTCs a positive ReadDTCInformation response reports (udsoncan's interpretation)."""
    import udsoncan
    from udsoncan import services

    if len(transaction.request) < 2:
        return []
    subfunction = transaction.request[1] & 0x7F

    class _Raw(udsoncan.DidCodec):
        def __init__(self, size):
            self.size = size

        def decode(self, payload):
            return bytes(payload).hex()

        def __len__(self):
            return self.size

    try:
        services.ReadDTCInformation.interpret_response(
            response, subfunction, dtc_snapshot_did_size=2,
            didconfig={did: _Raw(n) for did, n in SNAPSHOT_DIDS.items()})
    except Exception:  # a response udsoncan cannot interpret, or a sub-function it lacks
        return []
    data = response.service_data
    out = []
    for dtc in getattr(data, "dtcs", None) or []:
        status = dtc.status.get_byte_as_int()
        entry = {"dtc": f"0x{dtc.id:06X}", "status": f"0x{status:02X}", "bits": status_bits(status)}
        if getattr(dtc, "snapshots", None):
            entry["snapshots"] = [{"record": s.record_number, "did": f"0x{s.did:04X}",
                                   "data": s.data} for s in dtc.snapshots]
        out.append(entry)
    if not out and getattr(data, "dtc_count", None) is not None:
        return [{"count": data.dtc_count}]
    return out


class UdsDecoder:
    """Takes the trace's frames in log order (feed), then says what UDS did (summary)."""

    def __init__(self, ids: Optional[Dict[str, int]] = None):
        self.ids = dict(ids or {"physical": PHYS_REQ, "functional": FUNC_REQ, "response": PHYS_RSP})
        self.by_id = {v: k for k, v in self.ids.items()}
        self.errors: Dict[str, int] = {}
        self.frames = {k: 0 for k in self.ids}
        self.rx = {k: _Reassembler(k, self.errors) for k in self.ids}
        self.outstanding: List[Transaction] = []
        self.transactions: List[Transaction] = []
        self.counts = {"requests": 0, "responses": 0, "positive": 0, "negative": 0,
                       "response_pending": 0, "unanswered": 0, "unsolicited_responses": 0}
        self.services: Dict[str, Dict[str, int]] = {}
        self.nrcs: Dict[str, int] = {}
        self.dtcs: Dict[str, dict] = {}
        self.response_ms: List[float] = []
        self.unanswered: List[Transaction] = []  # closed by a later request without a response

    def wants(self, arbitration_id: int) -> bool:
        return arbitration_id in self.by_id

    def feed(self, ts: float, arbitration_id: int, data: bytes) -> None:
        channel = self.by_id.get(arbitration_id)
        if channel is None:
            return
        self.frames[channel] += 1
        message = self.rx[channel].feed(ts, bytes(data))
        if message is None or not message.payload:
            return
        if channel == "response":
            self._response(message)
        else:
            self._request(message)

    def _service(self, name: str) -> Dict[str, int]:
        return self.services.setdefault(name, {"requests": 0, "positive": 0, "negative": 0})

    def _request(self, m: Message) -> None:
        sid = m.payload[0]
        t = Transaction(m.start_s, m.channel, m.payload, _service_name(sid), sid)
        self.counts["requests"] += 1
        self._service(t.service)["requests"] += 1
        for old in [o for o in self.outstanding if o.addressing == m.channel]:
            self.outstanding.remove(old)  # the tester has moved on: unanswered
            self.unanswered.append(old)
        self.outstanding.append(t)
        if len(self.transactions) < MAX_TRANSACTIONS_KEPT:
            self.transactions.append(t)

    def _response(self, m: Message) -> None:
        from udsoncan import Response

        payload = m.payload
        negative = payload[0] == 0x7F
        sid = (payload[1] if len(payload) > 1 else -1) if negative else payload[0] - 0x40
        match = next((t for t in reversed(self.outstanding) if t.sid == sid), None)
        if match is None:
            self.counts["unsolicited_responses"] += 1
            return
        nrc = payload[2] if negative and len(payload) > 2 else None
        if negative and nrc == RESPONSE_PENDING:
            match.pending += 1
            self.counts["response_pending"] += 1
            return
        self.outstanding.remove(match)
        self.counts["responses"] += 1
        match.response, match.response_s, match.positive = payload, m.end_s, not negative
        self.response_ms.append((m.end_s - match.start_s) * 1e3)
        service = self._service(match.service)
        if negative:
            match.nrc = nrc
            match.nrc_name = _nrc_name(nrc) if nrc is not None else "truncated negative response"
            self.counts["negative"] += 1
            service["negative"] += 1
            self.nrcs[match.nrc_name] = self.nrcs.get(match.nrc_name, 0) + 1
            return
        self.counts["positive"] += 1
        service["positive"] += 1
        if sid == 0x19:
            try:
                response = Response.from_payload(payload)
            except Exception:
                self.errors["uninterpretable_responses"] = self.errors.get("uninterpretable_responses", 0) + 1
                return
            match.dtcs = _dtcs_of(match, response)
            for d in match.dtcs:
                if "dtc" in d:
                    seen = self.dtcs.setdefault(d["dtc"], {"first_s": match.start_s, "reports": 0})
                    seen.update(status=d["status"], bits=d["bits"], last_s=match.start_s)
                    seen["reports"] += 1

    def summary(self, t0: float = 0.0) -> Optional[dict]:
        """The UDS section of hhv-trace's summary (times relative to the log time `t0`, e.g. the
        trace's first frame); None when the trace has no UDS frame."""
        if not any(self.frames.values()):
            return None
        unanswered = self.unanswered + self.outstanding
        counts = dict(self.counts, unanswered=len(unanswered))
        ms = sorted(self.response_ms)
        return {
            "ids": {k: f"0x{v:03X}" for k, v in self.ids.items()},
            "frames": dict(self.frames),
            "flow_control_frames": {k: r.flow_control for k, r in self.rx.items()},
            "isotp_errors": dict(sorted(self.errors.items())),
            **counts,
            "services": dict(sorted(self.services.items())),
            "negative_responses": dict(sorted(self.nrcs.items())),
            "response_time_ms": None if not ms else {
                "p50": ms[len(ms) // 2], "max": ms[-1], "min": ms[0]},
            "dtcs": {k: dict(v, first_s=v["first_s"] - t0, last_s=v["last_s"] - t0)
                     for k, v in sorted(self.dtcs.items())},
            "unanswered_requests": [t.as_dict(t0) for t in unanswered[:20]],
            "transactions": len(self.transactions),
        }


def decode_frames(frames, ids: Optional[Dict[str, int]] = None) -> UdsDecoder:
    """A UdsDecoder fed with (timestamp, arbitration id, data) tuples in log order."""
    d = UdsDecoder(ids)
    for ts, ident, data in frames:
        d.feed(ts, ident, data)
    return d


def render_lines(u: Optional[dict]) -> List[str]:
    """The UDS section of the text summary (nothing without UDS traffic)."""
    if not u:
        return []
    f = u["frames"]
    lines = ["", f"UDS         {u['requests']} requests ({f['physical']} + {f['functional']} frames on "
                 f"{u['ids']['physical']} / {u['ids']['functional']}), {u['responses']} responses "
                 f"({f['response']} frames on {u['ids']['response']}): {u['positive']} positive, "
                 f"{u['negative']} negative, {u['unanswered']} unanswered"]
    if u["response_time_ms"]:
        r = u["response_time_ms"]
        lines.append(f"            response time p50 {r['p50']:.1f} ms, max {r['max']:.1f} ms")
    for name, s in u["services"].items():
        lines.append(f"  {name:<34} {s['requests']:>5} req {s['positive']:>5} pos {s['negative']:>5} neg")
    if u["negative_responses"]:
        lines.append("  NRCs      " + "  ".join(f"{k}: {v}" for k, v in u["negative_responses"].items()))
    for dtc, d in u["dtcs"].items():
        lines.append(f"  DTC {dtc}  status {d['status']} ({', '.join(d['bits']) or 'none'}), "
                     f"reported {d['reports']}x from t = {d['first_s']:.2f} s")
    if u["isotp_errors"]:
        lines.append("  ISO-TP    " + "  ".join(f"{k}: {v}" for k, v in u["isotp_errors"].items()))
    return lines


def transaction_lines(decoder: UdsDecoder, t0: float = 0.0) -> List[str]:
    """One line per request: time, addressing, service, request and response bytes, NRC, DTCs."""
    out = []
    for t in decoder.transactions:
        answer = ("no response" if t.response is None else
                  (f"+ {t.response.hex()}" if t.positive else f"- {t.nrc_name} ({t.response.hex()})"))
        delay = "" if t.response_s is None else f" {1e3 * (t.response_s - t.start_s):.1f} ms"
        out.append(f"{t.start_s - t0:10.4f} {t.addressing[:4]} {t.service:<32} {t.request.hex():<16} "
                   f"{answer}{delay}")
        for d in t.dtcs:
            if "dtc" in d:
                out.append(f"{'':16}DTC {d['dtc']} status {d['status']} ({', '.join(d['bits'])})")
    return out
