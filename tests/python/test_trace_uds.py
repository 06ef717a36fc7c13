# hhv-trace's UDS decoding (tools/hhv_trace/uds.py) on a synthesised trace: can-isotp segments a
# tester's requests and the server's responses beside the control frames; the summary names them.
"""A trace of a control run (hhv_trace.synth) with a UDS conversation woven in, its ISO-TP frames
made by two can-isotp transport layers (the tester on 0x7E0/0x7DF, the ECU on 0x7E8) and the
payloads by udsoncan, as docs/uds.md's server answers them: ReadDataByIdentifier (multi-frame),
ReadDTCInformation 0x02 and 0x04 with DTC statuses and a snapshot, a negative response, a
responsePending before the answer, a functional TesterPresent, a suppressed positive response.
Then `hhv-trace summary --json` and `hhv-trace uds` must report exactly that; broken ISO-TP
(a wrong sequence number, a consecutive frame without first frame) is counted, not fatal."""
import json
import os
import subprocess
import sys
from pathlib import Path

import cantools
import pytest

SOURCE = Path(os.environ.get("HHV_SOURCE_DIR", Path(__file__).resolve().parents[2]))
DBC = SOURCE / "can_dbc" / "hhv.dbc"
TOOLS_ENV = dict(os.environ, PYTHONPATH=str(SOURCE / "tools"))
sys.path.insert(0, str(SOURCE / "tools"))

isotp = pytest.importorskip("isotp")
pytest.importorskip("udsoncan")
import can  # noqa: E402

from hhv_trace import synth  # noqa: E402
from hhv_trace.uds import decode_frames, status_bits  # noqa: E402

FREEZE = bytes(range(34))  # a 34-byte snapshot record of DID 0xFD10
VERSION = b"hhv-hil 0.1.0"
# (addressing, request, [responses]) in order; [] = no response on the bus.
CONVERSATION = [
    ("physical", b"\x22\xf1\x95", [b"\x62\xf1\x95" + VERSION]),
    ("physical", b"\x19\x02\x08", [b"\x59\x02\x7f\xf0\x02\x83\x2f\xf0\x03\x81\x28\x1a\x00\x00\x09"]),
    ("physical", b"\x19\x04\xf0\x02\x83\x01",
     [b"\x59\x04\xf0\x02\x83\x2f\x01\x01\xfd\x10" + FREEZE]),
    ("physical", b"\x27\x01", [b"\x7f\x27\x11"]),
    ("physical", b"\x10\x03", [b"\x7f\x10\x78", b"\x50\x03\x00\x32\x01\xf4"]),
    ("functional", b"\x3e\x00", [b"\x7e\x00"]),
    ("physical", b"\x3e\x80", []),
    ("physical", b"\x14\xff\xff\xff", [b"\x54"]),
]


class Wire:
    """The frames the two ISO-TP layers put on the bus, stamped 1 ms apart from t0."""

    def __init__(self, t0):
        self.t = t0
        self.frames = []
        self.inbox = {}

    def txfn(self, owner):
        def send(msg):
            self.t += 0.001
            self.frames.append(can.Message(timestamp=self.t, arbitration_id=msg.arbitration_id,
                                           is_extended_id=False, data=bytes(msg.data)))
            for rxid, box in self.inbox.items():
                if rxid == msg.arbitration_id and box is not owner:
                    box.append(msg)
        return send


def layer(wire, txid, rxid, box):
    wire.inbox[rxid] = box if rxid not in wire.inbox else wire.inbox[rxid]
    return isotp.TransportLayerLogic(
        rxfn=lambda: box.pop(0) if box else None, txfn=wire.txfn(box),
        address=isotp.Address(isotp.AddressingMode.Normal_11bits, txid=txid, rxid=rxid),
        params={"tx_padding": 0xCC, "tx_data_min_length": 8, "stmin": 0, "blocksize": 0})


def conversation_frames(t0):
    """The conversation's CAN frames (can.Message, stamped from t0) through can-isotp."""
    wire = Wire(t0)
    tester_box, ecu_box = [], []
    wire.inbox = {0x7E8: tester_box, 0x7E0: ecu_box}
    tester = layer(wire, 0x7E0, 0x7E8, tester_box)
    ecu = layer(wire, 0x7E8, 0x7E0, ecu_box)
    functional = isotp.TransportLayerLogic(
        rxfn=lambda: None, txfn=wire.txfn(tester_box),
        address=isotp.Address(isotp.AddressingMode.Normal_11bits, txid=0x7DF, rxid=0x7E8),
        params={"tx_padding": 0xCC, "tx_data_min_length": 8})

    def pump():
        for _ in range(200):
            before = len(wire.frames)
            for tl in (tester, ecu, functional):
                tl.process()
            if len(wire.frames) == before and not any(tl.transmitting() for tl in (tester, ecu, functional)):
                return

    for addressing, request, responses in CONVERSATION:
        (functional if addressing == "functional" else tester).send(request)
        pump()
        if addressing == "physical":
            assert bytes(ecu.recv()) == request
        for r in responses:
            wire.t += 0.005
            ecu.send(r)
            pump()
            assert bytes(tester.recv()) == r
        wire.t += 0.05
    return wire.frames


@pytest.fixture(scope="module")
def db():
    return cantools.database.load_file(str(DBC))


@pytest.fixture(scope="module")
def trace_path(db, tmp_path_factory):
    """300 steps of a control run with the conversation from step 50 on, as a candump log."""
    control = list(synth.steps(db, 300, lambda k: {"PLANT_WHEEL": {"VehicleSpeed": 5.0}}))
    uds = conversation_frames(0.5)
    frames = sorted(control + uds, key=lambda m: m.timestamp)
    path = tmp_path_factory.mktemp("uds") / "run.log"
    synth.write(path, frames)
    return path


def hhv_trace(*args):
    r = subprocess.run([sys.executable, "-m", "hhv_trace", "--no-progress", *map(str, args)],
                       capture_output=True, text=True, env=TOOLS_ENV, timeout=120)
    assert r.returncode == 0, r.stderr
    return r.stdout


def test_the_summary_names_services_nrcs_and_dtcs(trace_path):
    s = json.loads(hhv_trace("summary", "--json", trace_path))
    u = s["uds"]
    assert u["requests"] == len(CONVERSATION)
    assert u["responses"] == 7 and u["response_pending"] == 1 and u["unanswered"] == 1
    assert u["positive"] == 6 and u["negative"] == 1
    assert u["negative_responses"] == {"ServiceNotSupported": 1}
    assert u["isotp_errors"] == {}
    assert u["services"]["ReadDTCInformation"] == {"requests": 2, "positive": 2, "negative": 0}
    assert u["services"]["TesterPresent"]["requests"] == 2
    # Multi-frame: the tester's flow control for 0x62, 0x59 02 and 0x59 04.
    assert u["flow_control_frames"]["physical"] == 3
    assert u["unanswered_requests"][0]["request"] == "3e80"
    dtcs = u["dtcs"]
    assert set(dtcs) == {"0xF00283", "0xF00381", "0x1A0000"}
    assert dtcs["0xF00283"]["status"] == "0x2F" and dtcs["0xF00283"]["reports"] == 2
    assert dtcs["0xF00283"]["bits"] == ["testFailed", "testFailedThisOperationCycle", "pendingDTC",
                                        "confirmedDTC", "testFailedSinceLastClear"]
    assert dtcs["0xF00381"]["bits"] == ["confirmedDTC", "testFailedSinceLastClear"]
    assert 0.5 < dtcs["0xF00283"]["first_s"] < dtcs["0xF00283"]["last_s"] < 3.0  # from the log start
    # The control frames are unaffected, and UDS frames are not unknown IDs.
    assert s["frames"]["unknown_id"] == 0
    assert s["messages"]["ECU_COMMAND"]["count"] == 300
    text = hhv_trace("summary", trace_path)
    assert "UDS         8 requests" in text and "ServiceNotSupported: 1" in text
    assert "DTC 0xF00283  status 0x2F" in text


def test_the_uds_command_lists_each_transaction(trace_path):
    out = hhv_trace("uds", "--json", trace_path)
    transactions = json.loads(out)["transactions"]
    assert [t["service"] for t in transactions] == [
        "ReadDataByIdentifier", "ReadDTCInformation", "ReadDTCInformation", "SecurityAccess",
        "DiagnosticSessionControl", "TesterPresent", "TesterPresent", "ClearDiagnosticInformation"]
    assert transactions[0]["response"] == (b"\x62\xf1\x95" + VERSION).hex()
    assert transactions[3]["nrc"] == "0x11" and transactions[3]["nrc_name"] == "ServiceNotSupported"
    assert transactions[4]["pending"] == 1 and transactions[4]["positive"] is True
    assert transactions[5]["addressing"] == "functional" and transactions[5]["response"] == "7e00"
    snap = transactions[2]["dtcs"][0]
    assert snap["dtc"] == "0xF00283" and snap["snapshots"][0]["did"] == "0xFD10"
    assert snap["snapshots"][0]["data"] == FREEZE.hex()
    assert all(t["response_time_ms"] is None or 0 < t["response_time_ms"] < 100 for t in transactions)
    assert 0.5 <= transactions[0]["t_s"] < transactions[-1]["t_s"] < 3.0  # from the log start
    text = hhv_trace("uds", trace_path)
    assert "SecurityAccess" in text and "- ServiceNotSupported (7f2711)" in text
    assert "DTC 0xF00381 status 0x28 (confirmedDTC, testFailedSinceLastClear)" in text


def test_broken_isotp_is_counted_and_the_rest_still_decoded():
    pad = b"\xcc" * 8
    frames = [
        (0.00, 0x7E0, b"\x21\x00" + pad[:6]),               # CF without FF
        (0.01, 0x7E0, b"\x10\x0a\x22\xf1\x95\xf1\x86\xfd"),   # FF of 10 bytes
        (0.02, 0x7E8, b"\x30\x00\x0a" + pad[:5]),             # the server's FC
        (0.03, 0x7E0, b"\x22\x00\x01\x02" + pad[:4]),         # CF #2 instead of #1
        (0.04, 0x7E0, b"\x03\x22\xf1\x86" + pad[:4]),         # a good SF after it
        (0.05, 0x7E8, b"\x04\x62\xf1\x86\x01" + pad[:3]),
        (0.06, 0x7E8, b"\x07\x62\xf1"),                      # SF longer than its frame: malformed
        (0.07, 0x7E8, b"\x03\x7f\x22\x31" + pad[:4]),        # answers nothing outstanding
    ]
    d = decode_frames(frames)
    s = d.summary()
    assert s["isotp_errors"] == {"malformed_frames": 1, "unexpected_consecutive_frames": 1,
                               "wrong_sequence_numbers": 1}
    assert s["requests"] == 1 and s["positive"] == 1 and s["unsolicited_responses"] == 1
    assert s["flow_control_frames"]["response"] == 1
    assert status_bits(0x50) == ["testNotCompletedSinceLastClear", "testNotCompletedThisOperationCycle"]


def test_a_trace_without_uds_has_no_uds_section(db, tmp_path):
    path = tmp_path / "plain.log"
    synth.write(path, synth.steps(db, 20, lambda k: {}))
    s = json.loads(hhv_trace("summary", "--json", path))
    assert s["uds"] is None
    assert "no UDS frame" in hhv_trace("uds", path)


def test_a_lost_response_leaves_its_request_unanswered_not_mispaired():
    pad = b"\xcc" * 4
    frames = [
        (0.00, 0x7E0, b"\x03\x22\xfd\x04" + pad),   # its response lost by the recorder
        (1.00, 0x7E0, b"\x03\x22\xfd\x02" + pad),   # the tester moved on
        (1.01, 0x7E8, b"\x05\x62\xfd\x02\x02\x00" + pad[:2]),
    ]
    s = decode_frames(frames).summary()
    assert s["positive"] == 1 and s["unanswered"] == 1
    assert s["unanswered_requests"][0]["request"] == "22fd04"
    assert s["response_time_ms"]["max"] < 20


def test_a_real_tester_session_with_the_server_decodes_completely():
    """tests/python/data/uds_vcan_tester.log: the UDS frames of a candump -L of
    tests/hil/test_uds_vcan.py in the vcan VM (udsoncan + can-isotp against `hhv ecu`)."""
    log = SOURCE / "tests" / "python" / "data" / "uds_vcan_tester.log"
    u = json.loads(hhv_trace("summary", "--json", log))["uds"]
    assert (u["requests"], u["responses"], u["positive"], u["negative"]) == (25, 24, 17, 7)
    assert u["isotp_errors"] == {} and u["unsolicited_responses"] == 0
    # The one request without an answer: the functional unknown service (docs/uds.md).
    assert [(t["addressing"], t["request"]) for t in u["unanswered_requests"]] == [("functional", "2701")]
    assert u["negative_responses"] == {
        "IncorrectMessageLengthOrInvalidFormat": 1, "RequestOutOfRange": 1, "ServiceNotSupported": 1,
        "ServiceNotSupportedInActiveSession": 1, "SubFunctionNotSupported": 2,
        "SubFunctionNotSupportedInActiveSession": 1}
    # The injected faults' DTCs, confirmed, as the server reported them.
    assert {"0xF00283", "0xF00381", "0x1A0000"} <= set(u["dtcs"])
    assert u["dtcs"]["0xF00283"]["status"] == "0x2E"
    snap = [t for t in json.loads(hhv_trace("uds", "--json", log))["transactions"]
            if t["request"] == "1904f0028301"][0]
    assert snap["dtcs"][0]["snapshots"][0]["did"] == "0xFD10"
