# UDS on the ECU image (hhv_ecu_m4f.elf) under QEMU, over SLCAN on UART0: the same server as
# `hhv ecu`, read and reset while the controller steps at 10 ms; its DTC memory is .noinit RAM.
"""The UDS server of the image, end to end (docs/uds.md).

The image runs in real time (SysTick steps, no plant). Over the SLCAN port of
tests/python/test_pil_slcan.py the test is an ISO-TP tester on UDS_PHYS_REQ (0x7E0): a single-frame
ReadDataByIdentifier (the session), a multi-frame one (the software version: first frame, the
tester's flow control, consecutive frames), ReadDTCInformation, and ECUReset softReset, after which
the controller's step count starts again; the control frames go on meanwhile. The ELF puts the
DTC memory in a .noinit section that takes no load image (NOBITS), so start-up leaves it alone.
"""
import shutil
import subprocess

import pytest

from test_pil_slcan import IMAGE, image, slcan_line  # noqa: F401  (the fixture, by name)

REQUEST, RESPONSE, COMMAND = 0x7E0, 0x7E8, 0x090
PAD = 0xCC


class IsoTpTester:
    """A minimal ISO-TP tester on the image's SLCAN port: one request at a time."""

    def __init__(self, port):
        self.port = port
        self.commands_seen = 0

    def frame(self):
        f = self.port.frame()
        assert f is not None and not isinstance(f, str), f"no frame from the image: {f!r}"
        if f[0] == COMMAND:
            self.commands_seen += 1
        return f

    def response_frame(self):
        for _ in range(2000):
            ident, data = self.frame()
            if ident == RESPONSE:
                assert len(data) == 8, data.hex()  # DLC 8, padded
                return data
        raise AssertionError("no UDS response frame")

    def request(self, payload):
        assert len(payload) <= 7
        self.port.send(slcan_line(REQUEST, bytes([len(payload)]) + payload +
                                  bytes([PAD] * (7 - len(payload)))))
        first = self.response_frame()
        kind = first[0] >> 4
        if kind == 0:
            return first[1:1 + (first[0] & 0x0F)]
        assert kind == 1, first.hex()
        length = ((first[0] & 0x0F) << 8) | first[1]
        data = bytearray(first[2:])
        self.port.send(slcan_line(REQUEST, bytes([0x30, 0x00, 0x00, PAD, PAD, PAD, PAD, PAD])))
        seq = 1
        while len(data) < length:
            cf = self.response_frame()
            assert cf[0] == 0x20 | seq, cf.hex()
            data += cf[1:]
            seq = (seq + 1) & 0x0F
        return bytes(data[:length])


@pytest.mark.parametrize("image", ["realtime"], indirect=True)
def test_uds_on_the_image_reads_identifiers_dtcs_and_resets(image):
    _, port = image
    port.send(b"O\r")
    assert port.line() == ""
    t = IsoTpTester(port)
    assert t.request(b"\x22\xf1\x86") == b"\x62\xf1\x86\x01"  # default session
    assert t.request(b"\x22\xf1\x95") == b"\x62\xf1\x95" + b"hhv-hil 0.1.0"  # FF + FC + 2 CFs
    supported = t.request(b"\x19\x0a")  # reportSupportedDTC: the 31 DTCs, none tested yet
    assert supported[:3] == b"\x59\x0a\x7f" and len(supported) == 3 + 31 * 4
    assert supported[3:7] == b"\xf0\x01\x87\x50"  # PLANT_SYNC timeout, cleared status
    assert t.request(b"\x27\x01") == b"\x7f\x27\x11"  # serviceNotSupported
    steps = t.request(b"\x22\xfd\x04")
    assert steps[:3] == b"\x62\xfd\x04"
    before = int.from_bytes(steps[7:11], "big")
    assert before > 10
    assert t.request(b"\x11\x03") == b"\x51\x03"
    after = int.from_bytes(t.request(b"\x22\xfd\x04")[7:11], "big")
    assert after < before, (before, after)
    assert t.commands_seen > 10  # the control loop ran on


def test_the_dtc_memory_is_in_noinit_ram_that_startup_leaves_alone():
    readelf = shutil.which("arm-none-eabi-readelf")
    if not IMAGE.exists() or readelf is None:
        pytest.skip("needs build-m4f/bin/hhv_ecu_m4f.elf and arm-none-eabi-readelf")
    sections = subprocess.run([readelf, "-SW", str(IMAGE)], capture_output=True, text=True,
                              check=True).stdout
    noinit = [line for line in sections.splitlines() if " .noinit " in line]
    assert len(noinit) == 1 and " NOBITS " in noinit[0], sections
    symbols = subprocess.run([readelf, "-sW", "-C", str(IMAGE)], capture_output=True, text=True,
                             check=True).stdout
    dtc = [line for line in symbols.splitlines() if "g_dtc_storage" in line]
    assert dtc, "g_dtc_storage not found"
    index = noinit[0].split("]")[0].split("[")[1].strip()
    assert dtc[0].split()[6] == index, (dtc[0], noinit[0])
