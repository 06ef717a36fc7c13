# E2E protection of HIL-bus frames as docs/can-contract.md and firmware/include/hhv/can/e2e.hpp
# define it: CRC-8/SAE-J1850 over the data ID (low, high byte) and payload bytes 1..7, counter in byte 1.
"""E2E CRC and alive-counter checking, the Python twin of hhv::can::e2e (no Python one existed).

CRC-8/SAE-J1850: polynomial 0x1D, init 0xFF, xorout 0xFF, MSB first (check value 0x4B over
"123456789"). The CRC sits in byte 0; the 4-bit alive counter in the low nibble of byte 1.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

CRC8_POLYNOMIAL = 0x1D
CRC8_INIT = 0xFF
CRC8_XOR_OUT = 0xFF
E2E_DLC = 8
CRC_BYTE = 0
COUNTER_BYTE = 1
COUNTER_MASK = 0x0F


def _make_table() -> tuple:
    table = []
    for byte in range(256):
        reg = byte
        for _ in range(8):
            reg = ((reg << 1) ^ CRC8_POLYNOMIAL) & 0xFF if reg & 0x80 else (reg << 1) & 0xFF
        table.append(reg)
    return tuple(table)


_TABLE = _make_table()


def crc8_sae_j1850(data: bytes, reg: int = CRC8_INIT, final: bool = True) -> int:
    """CRC-8/SAE-J1850 of `data` starting from register `reg`; XORs 0xFF at the end if `final`."""
    for b in data:
        reg = _TABLE[reg ^ b]
    return reg ^ CRC8_XOR_OUT if final else reg


def crc_of(data: bytes, data_id: int) -> int:
    """E2E CRC of an 8-byte payload: over data_id low byte, high byte, then bytes 1..7."""
    return crc8_sae_j1850(bytes((data_id & 0xFF, (data_id >> 8) & 0xFF)) + bytes(data[1:8]))


def protect(data: bytes, data_id: int, counter: int) -> bytes:
    """Writes `counter` (0..15) into byte 1's low nibble and the CRC into byte 0. Returns the
    new 8 bytes; raises ValueError for a payload that is not 8 bytes or a counter above 15."""
    if len(data) != E2E_DLC:
        raise ValueError(f"E2E payload must be {E2E_DLC} bytes, got {len(data)}")
    if not 0 <= counter <= COUNTER_MASK:
        raise ValueError(f"alive counter must be 0..15, got {counter}")
    out = bytearray(data)
    out[COUNTER_BYTE] = (out[COUNTER_BYTE] & ~COUNTER_MASK & 0xFF) | counter
    out[CRC_BYTE] = crc_of(out, data_id)
    return bytes(out)


@dataclass
class E2eReceiver:
    """One message stream's E2E state and fault counters, as hhv::can::E2eReceiverState:
    frames with a bad DLC or CRC are dropped and leave the sequence alone."""

    last_counter: Optional[int] = None
    accepted_frames: int = 0
    crc_errors: int = 0
    dlc_errors: int = 0
    repeated_frames: int = 0
    skip_events: int = 0
    lost_frames: int = 0

    def check(self, data: bytes, data_id: int) -> str:
        """Checks one frame. Returns 'ok', 'initial', 'repeated', 'skipped', 'crc_mismatch' or
        'wrong_dlc' and counts it."""
        if len(data) != E2E_DLC:
            self.dlc_errors += 1
            return "wrong_dlc"
        if data[CRC_BYTE] != crc_of(data, data_id):
            self.crc_errors += 1
            return "crc_mismatch"
        self.accepted_frames += 1
        counter = data[COUNTER_BYTE] & COUNTER_MASK
        previous, self.last_counter = self.last_counter, counter
        if previous is None:
            return "initial"
        delta = (counter - previous) & COUNTER_MASK
        if delta == 0:
            self.repeated_frames += 1
            return "repeated"
        if delta == 1:
            return "ok"
        self.skip_events += 1
        self.lost_frames += delta - 1
        return "skipped"
