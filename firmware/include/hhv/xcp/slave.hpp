// The XCP slave's protocol core: a plain state struct (session, MTA, the dynamic DAQ lists) and
// two pure functions, one command in → at most one response out, and one event → its DAQ DTOs.
#pragma once
#include <cstdint>

#include "hhv/can/crc32.hpp"
#include "hhv/control/grow_only.hpp"
#include "hhv/xcp/memory.hpp"
#include "hhv/xcp/protocol.hpp"

namespace hhv::xcp {

inline constexpr std::uint8_t kMaxCto = 8;           ///< bytes of a command or response (CAN)
inline constexpr std::uint8_t kMaxDto = 8;           ///< bytes of a DAQ DTO (CAN)
inline constexpr std::uint8_t kOdtPayload = kMaxDto - 1;  ///< data bytes of an ODT after its PID
inline constexpr std::uint8_t kMaxUpload = kMaxCto - 1;   ///< bytes one UPLOAD returns
inline constexpr std::uint8_t kMaxDownload = kMaxCto - 2; ///< bytes one DOWNLOAD carries
inline constexpr std::uint8_t kMaxDaqLists = 2;      ///< dynamic DAQ lists
/// ODTs of all lists together: at most this many DAQ DTOs per event, which the DBC's bus load
/// (XCP_DTO, docs/xcp.md) counts.
inline constexpr std::uint8_t kMaxOdts = 2;
inline constexpr std::uint8_t kMaxOdtEntries = 2 * kOdtPayload;  ///< entries of all ODTs
inline constexpr std::uint16_t kEventCount = 1;      ///< event 0: after each 10 ms control step
inline constexpr std::uint32_t kMaxChecksumBytes = 1024;  ///< BUILD_CHECKSUM's largest block

/// One packet of the protocol layer (a CTO or a DTO): `length` bytes of `data` are meaningful.
struct Packet {
  std::uint8_t data[kMaxCto] = {};
  std::uint8_t length = 0;
};

/// Grow-only counters of the slave (saturating at 2^32 − 1, never reset).
struct SlaveCounters {
  std::uint32_t commands = 0;              ///< commands taken while connected (and CONNECTs)
  std::uint32_t ignored_disconnected = 0;  ///< commands other than CONNECT while disconnected
  std::uint32_t empty_packets = 0;         ///< packets without a command byte (ignored)
  std::uint32_t negative_responses = 0;    ///< ERR packets answered (SYNCH's not counted)
  std::uint32_t access_denied = 0;         ///< accesses outside the described objects or to
                                           ///< read-only ones (ERR_ACCESS_DENIED)
  std::uint32_t calibration_refused = 0;   ///< DOWNLOADs whose value failed the range check
  std::uint32_t daq_dtos = 0;              ///< DAQ DTOs produced
  std::uint32_t daq_overruns = 0;          ///< DAQ DTOs that did not fit the caller's buffer
};

/// Where the DAQ configuration is in FREE_DAQ → ALLOC_DAQ → ALLOC_ODT → ALLOC_ODT_ENTRY.
enum class AllocPhase : std::uint8_t { freed = 0, daq = 1, odt = 2, entry = 3 };

/// One ODT entry: `size` bytes sampled from `source` (checked against the memory map by
/// WRITE_DAQ; 0 until written).
struct OdtEntry {
  const std::uint8_t* source = nullptr;
  std::uint32_t address = 0;
  std::uint8_t size = 0;
};

/// One ODT: entries first_entry .. first_entry + entry_count − 1 of Slave::entries.
struct Odt {
  std::uint8_t first_entry = 0;
  std::uint8_t entry_count = 0;
};

/// One DAQ list: ODTs first_odt .. first_odt + odt_count − 1 (their absolute numbers are their
/// DTOs' PIDs), the event it samples on, its prescaler and run state.
struct DaqList {
  std::uint8_t first_odt = 0;
  std::uint8_t odt_count = 0;
  std::uint16_t event = 0;
  std::uint8_t prescaler = 1;        ///< a DTO set every `prescaler` events
  std::uint8_t prescaler_phase = 0;  ///< events since the last sample
  bool selected = false;             ///< START_STOP_DAQ_LIST select, for START_STOP_SYNCH
  bool running = false;
};

/// The whole slave: session, MTA, DAQ configuration, counters. 200-odd bytes; all static
/// (value-initialise it, `Slave s{};`: disconnected, nothing allocated).
struct Slave {
  bool connected = false;
  std::uint32_t mta = 0;  ///< memory transfer address (extension 0 only)
  AllocPhase alloc = AllocPhase::freed;
  std::uint8_t daq_count = 0;    ///< DAQ lists allocated
  std::uint8_t odt_count = 0;    ///< ODTs allocated (all lists)
  std::uint8_t entry_count = 0;  ///< ODT entries allocated (all ODTs)
  DaqList daq[kMaxDaqLists] = {};
  Odt odts[kMaxOdts] = {};
  OdtEntry entries[kMaxOdtEntries] = {};
  bool ptr_valid = false;     ///< SET_DAQ_PTR set the pointer (WRITE_DAQ advances it)
  std::uint8_t ptr_daq = 0;   ///< DAQ list of the pointer
  std::uint8_t ptr_odt = 0;   ///< absolute ODT of the pointer
  std::uint8_t ptr_entry = 0; ///< entry within that ODT
  SlaveCounters counters{};
};

namespace detail {

/// Little-endian 16-bit field at p. Returns it. Cost: O(1).
constexpr std::uint16_t get16(const std::uint8_t* p) noexcept {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
/// Little-endian 32-bit field at p. Returns it. Cost: O(1).
constexpr std::uint32_t get32(const std::uint8_t* p) noexcept {
  return std::uint32_t{p[0]} | (std::uint32_t{p[1]} << 8) | (std::uint32_t{p[2]} << 16) |
         (std::uint32_t{p[3]} << 24);
}
/// Writes v little-endian at p. Returns nothing. Cost: O(1).
constexpr void put16(std::uint8_t* p, std::uint16_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
/// Writes v little-endian at p. Returns nothing. Cost: O(1).
constexpr void put32(std::uint8_t* p, std::uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}

/// CRC-32/ISO-HDLC (checksum type 0x09, can/crc32.hpp) of n bytes of region r from address a.
/// Returns the CRC. Cost: two table steps per byte (n ≤ kMaxChecksumBytes; docs/xcp.md has the
/// instructions measured).
inline std::uint32_t crc32(const Region& r, std::uint32_t a, std::uint32_t n) noexcept {
  std::uint32_t crc = hhv::can::kCrc32Init;
  for (std::uint32_t i = 0; i < n; ++i) crc = hhv::can::crc32_update(crc, region_byte(r, a + i));
  return hhv::can::crc32_final(crc);
}

/// Stops every DAQ list and frees the configuration. Returns nothing. Cost: O(kMaxDaqLists).
inline void free_daq(Slave& s) noexcept {
  for (DaqList& d : s.daq) d = DaqList{};
  for (Odt& o : s.odts) o = Odt{};
  for (OdtEntry& e : s.entries) e = OdtEntry{};
  s.daq_count = s.odt_count = s.entry_count = 0;
  s.alloc = AllocPhase::freed;
  s.ptr_valid = false;
}

/// Whether any DAQ list runs. Returns true if one does. Cost: O(kMaxDaqLists).
inline bool any_running(const Slave& s) noexcept {
  for (const DaqList& d : s.daq) {
    if (d.running) return true;
  }
  return false;
}

}  // namespace detail

/// Bytes each command needs (its parameters included); shorter packets are ERR_CMD_SYNTAX.
/// Returns 0 for a command this slave does not serve. Cost: one switch.
constexpr std::uint8_t command_length(std::uint8_t code) noexcept {
  switch (code) {
    case cmd::kConnect: case cmd::kGetId: case cmd::kUpload: case cmd::kDownload:
    case cmd::kStartStopSynch: return 2;
    case cmd::kDisconnect: case cmd::kGetStatus: case cmd::kSynch: case cmd::kGetCommModeInfo:
    case cmd::kGetDaqProcessorInfo: case cmd::kFreeDaq: return 1;
    case cmd::kAllocDaq: case cmd::kStartStopDaqList: return 4;
    case cmd::kAllocOdt: return 5;
    case cmd::kAllocOdtEntry: case cmd::kSetDaqPtr: return 6;
    case cmd::kSetMta: case cmd::kShortUpload: case cmd::kBuildChecksum: case cmd::kWriteDaq:
    case cmd::kSetDaqListMode: return 8;
    default: return 0;
  }
}

/// Takes one command packet (`length` bytes at `cto`; CAN: the frame's DLC) and writes the
/// answer into `response`. Returns true if `response` is to be sent: a RES or an ERR; false
/// for an empty packet and, as the standard asks, for every command but CONNECT while
/// disconnected. Memory is reached only through `memory` (reads of its regions, writes
/// through its hook); anything else is ERR_ACCESS_DENIED, a parameter outside its range
/// ERR_OUT_OF_RANGE, a calibration value the hook refuses ERR_OUT_OF_RANGE with nothing
/// changed. Never faults, whatever the bytes. Cost: O(1) for every command but these —
/// UPLOAD/SHORT_UPLOAD/DOWNLOAD/WRITE_DAQ: one find_region() (≤ 255 region tests) and ≤ 7
/// bytes; BUILD_CHECKSUM: one find_region() and ≤ 1024 × 2 CRC table steps (≈ 10.8 k
/// instructions on the Cortex-M4F, docs/xcp.md); DOWNLOAD also the
/// hook's cost (the controller's calibration check).
inline bool handle_command(Slave& s, const Memory& memory, const std::uint8_t* cto,
                           std::uint8_t length, Packet& response) noexcept {
  using control::count_up;
  using detail::get16;
  using detail::get32;
  using detail::put16;
  using detail::put32;
  response = Packet{};
  if (cto == nullptr || length == 0U) {
    count_up(s.counters.empty_packets);
    return false;
  }
  if (length > kMaxCto) length = kMaxCto;
  const std::uint8_t code = cto[0];
  if (!s.connected && code != cmd::kConnect) {
    count_up(s.counters.ignored_disconnected);
    return false;
  }
  count_up(s.counters.commands);
  std::uint8_t* r = response.data;
  auto ok = [&](std::uint8_t n) {
    r[0] = pid::kResponse;
    response.length = n;
    return true;
  };
  auto error = [&](std::uint8_t e) {
    response = Packet{};
    r[0] = pid::kError;
    r[1] = e;
    response.length = 2;
    count_up(s.counters.negative_responses);
    if (e == err::kAccessDenied) count_up(s.counters.access_denied);
    return true;
  };
  const std::uint8_t needed = command_length(code);
  if (needed == 0U) return error(err::kCmdUnknown);
  if (length < needed) return error(err::kCmdSyntax);

  switch (code) {
    case cmd::kConnect:
      if (cto[1] != 0U) return error(err::kOutOfRange);  // mode 0 (normal) only
      s.connected = true;
      r[1] = kResourceCalPag | kResourceDaq;
      r[2] = kCommModeBasic;
      r[3] = kMaxCto;
      put16(r + 4, kMaxDto);
      r[6] = kProtocolLayerVersion;
      r[7] = kTransportLayerVersion;
      return ok(8);
    case cmd::kDisconnect:
      detail::free_daq(s);
      s.connected = false;
      return ok(1);
    case cmd::kGetStatus:
      r[1] = detail::any_running(s) ? kSessionDaqRunning : 0U;
      r[2] = 0;  // no resource is protected (no seed & key)
      return ok(6);  // reserved, session configuration id 0
    case cmd::kSynch:  // the defined answer is ERR_CMD_SYNCH (not counted as negative)
      r[0] = pid::kError;
      r[1] = err::kCmdSynch;
      response.length = 2;
      return true;
    case cmd::kGetCommModeInfo:
      r[7] = 0x10;  // driver version 1.0; no master block mode, no interleaving, no queue
      return ok(8);
    case cmd::kGetId: {
      std::uint32_t address = 0, size = 0;
      if (cto[1] == kIdAsciiText) {
        address = memory.ascii_id_address;
        size = memory.ascii_id_length;
      } else if (cto[1] == kIdA2lName) {
        address = memory.a2l_name_address;
        size = memory.a2l_name_length;
      }
      if (size != 0U) s.mta = address;  // the master UPLOADs it from the MTA (mode 0)
      put32(r + 4, size);               // 0: that identification is not available
      return ok(8);
    }
    case cmd::kSetMta:
      if (cto[3] != 0U) return error(err::kOutOfRange);  // address extension 0 only
      s.mta = get32(cto + 4);
      return ok(1);
    case cmd::kUpload:
    case cmd::kShortUpload: {
      const std::uint8_t n = cto[1];
      if (n == 0U || n > kMaxUpload) return error(err::kOutOfRange);
      std::uint32_t address = s.mta;
      if (code == cmd::kShortUpload) {
        if (cto[3] != 0U) return error(err::kOutOfRange);
        address = get32(cto + 4);
      }
      const Region* region = find_region(memory, address, n, false);
      if (region == nullptr) return error(err::kAccessDenied);
      for (std::uint8_t i = 0; i < n; ++i) {
        r[1 + i] = region_byte(*region, address + i);
      }
      s.mta = address + n;
      return ok(static_cast<std::uint8_t>(1 + n));
    }
    case cmd::kBuildChecksum: {
      const std::uint32_t n = get32(cto + 4);
      if (n == 0U) return error(err::kOutOfRange);
      if (n > kMaxChecksumBytes) {
        error(err::kOutOfRange);
        put32(r + 4, kMaxChecksumBytes);  // the largest block, as the standard asks
        response.length = 8;
        return true;
      }
      const Region* region = find_region(memory, s.mta, n, false);
      if (region == nullptr) return error(err::kAccessDenied);
      r[1] = kChecksumCrc32;
      put32(r + 4, detail::crc32(*region, s.mta, n));
      s.mta += n;
      return ok(8);
    }
    case cmd::kDownload: {
      const std::uint8_t n = cto[1];
      if (n == 0U || n > kMaxDownload) return error(err::kOutOfRange);
      if (length < 2U + n) return error(err::kCmdSyntax);
      if (memory.write == nullptr || find_region(memory, s.mta, n, true) == nullptr) {
        return error(err::kAccessDenied);
      }
      if (memory.write(memory.user, s.mta, cto + 2, n) != WriteResult::accepted) {
        count_up(s.counters.calibration_refused);
        return error(err::kOutOfRange);
      }
      s.mta += n;
      return ok(1);
    }
    case cmd::kGetDaqProcessorInfo:
      r[1] = kDaqPropertiesDynamicPrescaler;
      put16(r + 2, kMaxDaqLists);
      put16(r + 4, kEventCount);
      r[6] = 0;  // MIN_DAQ: no predefined lists
      r[7] = 0;  // DAQ_KEY_BYTE: no optimisation, free address extension, absolute ODT PIDs
      return ok(8);
    case cmd::kFreeDaq:
      detail::free_daq(s);
      return ok(1);
    case cmd::kAllocDaq: {
      if (s.alloc != AllocPhase::freed) return error(err::kSequence);
      const std::uint16_t count = get16(cto + 2);
      if (count > kMaxDaqLists) return error(err::kMemoryOverflow);
      s.daq_count = static_cast<std::uint8_t>(count);
      s.alloc = AllocPhase::daq;
      return ok(1);
    }
    case cmd::kAllocOdt: {
      if (s.alloc != AllocPhase::daq && s.alloc != AllocPhase::odt) return error(err::kSequence);
      const std::uint16_t list = get16(cto + 2);
      if (list >= s.daq_count) return error(err::kOutOfRange);
      DaqList& d = s.daq[list];
      if (d.odt_count != 0U) return error(err::kSequence);
      const std::uint8_t count = cto[4];
      if (count > kMaxOdts - s.odt_count) return error(err::kMemoryOverflow);
      d.first_odt = s.odt_count;
      d.odt_count = count;
      s.odt_count = static_cast<std::uint8_t>(s.odt_count + count);
      s.alloc = AllocPhase::odt;
      return ok(1);
    }
    case cmd::kAllocOdtEntry: {
      if (s.alloc != AllocPhase::odt && s.alloc != AllocPhase::entry) {
        return error(err::kSequence);
      }
      const std::uint16_t list = get16(cto + 2);
      if (list >= s.daq_count || cto[4] >= s.daq[list].odt_count) return error(err::kOutOfRange);
      Odt& o = s.odts[s.daq[list].first_odt + cto[4]];
      if (o.entry_count != 0U) return error(err::kSequence);
      const std::uint8_t count = cto[5];
      if (count > kOdtPayload) return error(err::kOutOfRange);
      if (count > kMaxOdtEntries - s.entry_count) return error(err::kMemoryOverflow);
      o.first_entry = s.entry_count;
      o.entry_count = count;
      s.entry_count = static_cast<std::uint8_t>(s.entry_count + count);
      s.alloc = AllocPhase::entry;
      return ok(1);
    }
    case cmd::kSetDaqPtr: {
      const std::uint16_t list = get16(cto + 2);
      if (list >= s.daq_count) return error(err::kOutOfRange);
      const DaqList& d = s.daq[list];
      if (d.running) return error(err::kDaqActive);
      if (cto[4] >= d.odt_count) return error(err::kOutOfRange);
      const std::uint8_t odt = static_cast<std::uint8_t>(d.first_odt + cto[4]);
      if (cto[5] >= s.odts[odt].entry_count) return error(err::kOutOfRange);
      s.ptr_valid = true;
      s.ptr_daq = static_cast<std::uint8_t>(list);
      s.ptr_odt = odt;
      s.ptr_entry = cto[5];
      return ok(1);
    }
    case cmd::kWriteDaq: {
      if (!s.ptr_valid) return error(err::kSequence);
      if (s.daq[s.ptr_daq].running) return error(err::kDaqActive);
      const std::uint8_t size = cto[2];
      if (cto[1] != 0xFFU || size == 0U || size > kOdtPayload || cto[3] != 0U) {
        return error(err::kOutOfRange);  // no bit offsets, 1..7 bytes, extension 0
      }
      const std::uint32_t address = get32(cto + 4);
      const Region* region = find_region(memory, address, size, false);
      if (region == nullptr) return error(err::kAccessDenied);
      const Odt& o = s.odts[s.ptr_odt];
      unsigned bytes = size;
      for (std::uint8_t i = 0; i < o.entry_count; ++i) {
        if (i != s.ptr_entry) bytes += s.entries[o.first_entry + i].size;
      }
      if (bytes > kOdtPayload) return error(err::kDaqConfig);
      OdtEntry& e = s.entries[o.first_entry + s.ptr_entry];
      e.source = region->data + (address - region->address);
      e.address = address;
      e.size = size;
      if (++s.ptr_entry >= o.entry_count) s.ptr_valid = false;  // the ODT is full
      return ok(1);
    }
    case cmd::kSetDaqListMode: {
      const std::uint16_t list = get16(cto + 2);
      if (list >= s.daq_count) return error(err::kOutOfRange);
      DaqList& d = s.daq[list];
      if (d.running) return error(err::kDaqActive);
      if ((cto[1] & kDaqModeUnsupportedBits) != 0U) return error(err::kModeNotValid);
      const std::uint16_t event = get16(cto + 4);
      if (event >= kEventCount || cto[6] == 0U) return error(err::kOutOfRange);
      d.event = event;
      d.prescaler = cto[6];
      return ok(1);
    }
    case cmd::kStartStopDaqList: {
      const std::uint8_t mode = cto[1];
      const std::uint16_t list = get16(cto + 2);
      if (mode > 2U || list >= s.daq_count) return error(err::kOutOfRange);
      DaqList& d = s.daq[list];
      if (mode != 0U && d.odt_count == 0U) return error(err::kDaqConfig);
      if (mode == 0U) d.running = false;
      if (mode == 1U) {
        d.running = true;
        d.prescaler_phase = 0;
      }
      if (mode == 2U) d.selected = true;
      r[1] = d.first_odt;  // FIRST_PID: absolute ODT numbers
      return ok(2);
    }
    case cmd::kStartStopSynch: {
      const std::uint8_t mode = cto[1];
      if (mode > 2U) return error(err::kOutOfRange);
      for (std::uint8_t i = 0; i < s.daq_count; ++i) {
        DaqList& d = s.daq[i];
        if (mode == 0U) {
          d.running = false;
        } else if (d.selected) {
          d.running = mode == 1U;
          d.prescaler_phase = 0;
        }
        d.selected = false;
      }
      return ok(1);
    }
    default:
      return error(err::kCmdUnknown);
  }
}

/// Event `event` happened (event 0: a control step has just finished): every running DAQ list
/// of that event whose prescaler is due samples its ODTs, each into one DTO (PID = absolute ODT
/// number, then its entries' bytes in order), written to out[0..capacity). All lists sample
/// the same instant, so a DTO set is consistent. Returns the number of DTOs written; DTOs that
/// did not fit are counted as daq_overruns. Cost: ≤ kMaxOdts DTOs of ≤ 7 bytes, ≤
/// kMaxOdtEntries entry copies.
inline std::uint8_t sample_event(Slave& s, std::uint16_t event, Packet* out,
                                 std::uint8_t capacity) noexcept {
  using control::count_up;
  std::uint8_t written = 0;
  if (!s.connected) return 0;
  for (std::uint8_t l = 0; l < s.daq_count; ++l) {
    DaqList& d = s.daq[l];
    if (!d.running || d.event != event) continue;
    if (++d.prescaler_phase < d.prescaler) continue;
    d.prescaler_phase = 0;
    for (std::uint8_t k = 0; k < d.odt_count; ++k) {
      const std::uint8_t odt = static_cast<std::uint8_t>(d.first_odt + k);
      if (out == nullptr || written >= capacity) {
        count_up(s.counters.daq_overruns);
        continue;
      }
      Packet& p = out[written++];
      p = Packet{};
      p.data[0] = odt;
      std::uint8_t n = 1;
      const Odt& o = s.odts[odt];
      for (std::uint8_t i = 0; i < o.entry_count; ++i) {
        const OdtEntry& e = s.entries[o.first_entry + i];
        for (std::uint8_t b = 0; b < e.size && n < kMaxDto; ++b) p.data[n++] = e.source[b];
      }
      p.length = n;
      count_up(s.counters.daq_dtos);
    }
  }
  return written;
}

}  // namespace hhv::xcp
