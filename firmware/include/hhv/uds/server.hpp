// The UDS server's protocol core (ISO 14229-1): a plain state struct (session, DTC setting, a
// pending reset) and one pure function, one whole request in → at most one response out.
#pragma once
#include <cstdint>

#include "hhv/control/grow_only.hpp"
#include "hhv/uds/dtc.hpp"
#include "hhv/uds/isotp.hpp"
#include "hhv/uds/protocol.hpp"

namespace hhv::uds {

inline constexpr std::uint16_t kMaxRequest = isotp::kMaxRxMessage;   ///< longest request
inline constexpr std::uint16_t kMaxResponse = isotp::kMaxTxMessage;  ///< longest response
inline constexpr std::uint8_t kMaxDidsPerRequest = 8;  ///< ReadDataByIdentifier: DIDs per request

/// What the server reads of the ECU: the live values of the latest step (controller_diag.hpp
/// fills it after every step). Plain data.
struct EcuData {
  float command = 0;                 ///< α̂m sent
  bool command_valid = false;        ///< CmdValid
  std::uint8_t state = 0;            ///< EcuState
  std::uint8_t inactive_reason = 0;  ///< InactiveReason
  float accum_soc = 0;               ///< accumulator SOC (0 outside the accumulator mode)
  std::uint32_t sync_step = 0;       ///< SyncStep of the latest PLANT_SYNC
  std::uint32_t steps = 0;           ///< controller steps since reset
  std::uint32_t calibration_checksum = 0;  ///< CRC-32 of the tuning page in use
};

/// Grow-only counters of the server (saturating at 2^32 − 1, never reset).
struct ServerCounters {
  std::uint32_t requests = 0;            ///< requests handled
  std::uint32_t functional_requests = 0; ///< of which functionally addressed
  std::uint32_t positive_responses = 0;  ///< positive responses sent
  std::uint32_t negative_responses = 0;  ///< negative responses sent
  std::uint32_t suppressed = 0;          ///< responses not sent (suppressPosRsp, functional NRCs)
  std::uint32_t resets = 0;              ///< ECUResets accepted
  std::uint32_t session_timeouts = 0;    ///< non-default sessions ended by S3server
};

/// The server: session, DTC setting, a reset to perform, counters. Value-initialise it.
struct Server {
  Session session = Session::default_session;
  bool dtc_setting_on = true;         ///< ControlDTCSetting: DTC status bits update
  bool reset_requested = false;       ///< an ECUReset was accepted: reset after its response
  std::uint8_t reset_type = 0;        ///< its sub-function
  std::uint64_t last_request_us = 0;  ///< S3server runs from here
  ServerCounters counters{};
};

/// One response: `length` bytes of `data`.
struct Response {
  std::uint8_t data[kMaxResponse] = {};
  std::uint16_t length = 0;
};

namespace detail {
/// A negative response 0x7F SID NRC in `out`. Returns nothing. Cost: O(1).
inline void negative(Response& out, std::uint8_t service, std::uint8_t code) noexcept {
  out.data[0] = sid::kNegativeResponse;
  out.data[1] = service;
  out.data[2] = code;
  out.length = 3;
}
/// Whether a negative response with `code` to a functional request is left out (ISO 14229-1
/// 7.5: serviceNotSupported, subFunctionNotSupported, requestOutOfRange and the two "in active
/// session" codes are not sent). Cost: O(1).
constexpr bool suppressed_for_functional(std::uint8_t code) noexcept {
  return code == nrc::kServiceNotSupported || code == nrc::kSubFunctionNotSupported ||
         code == nrc::kRequestOutOfRange || code == nrc::kSubFunctionNotSupportedInActiveSession ||
         code == nrc::kServiceNotSupportedInActiveSession;
}
/// Leaves the non-default session: default session, DTC setting on again. Cost: O(1).
inline void to_default_session(Server& s) noexcept {
  s.session = Session::default_session;
  s.dtc_setting_on = true;
}
/// The bytes of DID `id` at `out` (room for `room` bytes). Returns the bytes written, 0 for a DID
/// this server does not read, 0xFFFF when they do not fit. Cost: O(13).
inline std::uint16_t read_did(std::uint16_t id, const Server& s, const EcuData& e,
                              std::uint8_t* out, std::uint16_t room) noexcept {
  std::uint8_t b[16] = {};
  std::uint16_t n = 0;
  switch (id) {
    case did::kActiveSession: b[0] = static_cast<std::uint8_t>(s.session); n = 1; break;
    case did::kSoftwareVersion:
      for (std::uint8_t i = 0; i < kSoftwareVersionLength; ++i) {
        b[i] = static_cast<std::uint8_t>(kSoftwareVersion[i]);
      }
      n = kSoftwareVersionLength;
      break;
    case did::kCalibrationChecksum: put_be32(b, e.calibration_checksum); n = 4; break;
    case did::kCommand:
      put_be_float(b, e.command);
      b[4] = e.command_valid ? 1U : 0U;
      n = 5;
      break;
    case did::kControllerState: b[0] = e.state; b[1] = e.inactive_reason; n = 2; break;
    case did::kAccumulatorSoc: put_be_float(b, e.accum_soc); n = 4; break;
    case did::kStepCounters: put_be32(b, e.sync_step); put_be32(b + 4, e.steps); n = 8; break;
    default: return 0;
  }
  if (n + 2U > room) return 0xFFFFU;
  put_be16(out, id);
  for (std::uint16_t i = 0; i < n; ++i) out[2 + i] = b[i];
  return static_cast<std::uint16_t>(n + 2U);
}
/// Whether DTC status `st` matches `mask` (any common bit among the supported ones). Cost: O(1).
constexpr bool matches(std::uint8_t st, std::uint8_t mask) noexcept {
  return (st & mask & status::kAvailabilityMask) != 0U;
}

/// DiagnosticSessionControl. Returns the NRC, 0 when positive (written to `out`). Cost: O(1).
inline std::uint8_t session_control(Server& s, const std::uint8_t* req, std::uint16_t len,
                                    Response& out) noexcept {
  if (len != 2U) return nrc::kIncorrectMessageLength;
  const std::uint8_t sub = static_cast<std::uint8_t>(req[1] & 0x7FU);
  if (sub == static_cast<std::uint8_t>(Session::default_session)) {
    to_default_session(s);
  } else if (sub == static_cast<std::uint8_t>(Session::extended_session)) {
    s.session = Session::extended_session;
  } else {
    return nrc::kSubFunctionNotSupported;
  }
  out.data[1] = sub;
  put_be16(out.data + 2, kP2ServerMaxMs);
  put_be16(out.data + 4, kP2StarServerMax10Ms);
  out.length = 6;
  return 0;
}

/// ECUReset. Returns the NRC, 0 when positive. Cost: O(1).
inline std::uint8_t ecu_reset(Server& s, const EcuData& e, const std::uint8_t* req,
                              std::uint16_t len, Response& out) noexcept {
  if (len < 2U) return nrc::kIncorrectMessageLength;
  const std::uint8_t sub = static_cast<std::uint8_t>(req[1] & 0x7FU);
  if (sub != reset::kHard && sub != reset::kSoft) return nrc::kSubFunctionNotSupported;
  if (sub == reset::kHard && s.session != Session::extended_session) {
    return nrc::kSubFunctionNotSupportedInActiveSession;
  }
  if (len != 2U) return nrc::kIncorrectMessageLength;
  // A controller still in INIT is restarting (or has not seen its plant): no reset on top.
  if (e.state == static_cast<std::uint8_t>(control::State::init)) return nrc::kConditionsNotCorrect;
  s.reset_requested = true;
  s.reset_type = sub;
  control::count_up(s.counters.resets);
  out.data[1] = sub;
  out.length = 2;
  return 0;
}

/// ReadDataByIdentifier. Returns the NRC, 0 when positive. Cost: ≤ kMaxDidsPerRequest reads.
inline std::uint8_t read_data(const Server& s, const EcuData& e, const std::uint8_t* req,
                              std::uint16_t len, Response& out) noexcept {
  if (len < 3U || (len - 1U) % 2U != 0U || (len - 1U) / 2U > kMaxDidsPerRequest) {
    return nrc::kIncorrectMessageLength;
  }
  std::uint16_t n = 1;
  bool any = false;
  for (std::uint16_t i = 1; i + 1U < len; i = static_cast<std::uint16_t>(i + 2U)) {
    const std::uint16_t w =
        read_did(get_be16(req + i), s, e, out.data + n, static_cast<std::uint16_t>(kMaxResponse - n));
    if (w == 0xFFFFU) return nrc::kResponseTooLong;
    if (w != 0U) any = true;
    n = static_cast<std::uint16_t>(n + w);
  }
  if (!any) return nrc::kRequestOutOfRange;  // none of the DIDs is served
  out.length = n;
  return 0;
}

/// ReadDTCInformation 0x01, 0x02, 0x04, 0x0A. Returns the NRC, 0 when positive.
/// Cost: O(kDtcCount).
inline std::uint8_t read_dtc(const DtcMemory& m, const std::uint8_t* req, std::uint16_t len,
                             Response& out) noexcept {
  if (len < 2U) return nrc::kIncorrectMessageLength;
  const std::uint8_t sub = static_cast<std::uint8_t>(req[1] & 0x7FU);
  out.data[1] = sub;
  switch (sub) {
    case report::kNumberOfDtcByStatusMask: {
      if (len != 3U) return nrc::kIncorrectMessageLength;
      std::uint16_t count = 0;
      for (const DtcRecord& r : m.records) {
        if (matches(r.status, req[2])) ++count;
      }
      out.data[2] = status::kAvailabilityMask;
      out.data[3] = kDtcFormatIso14229;
      put_be16(out.data + 4, count);
      out.length = 6;
      return 0;
    }
    case report::kDtcByStatusMask:
    case report::kSupportedDtc: {
      if (len != (sub == report::kDtcByStatusMask ? 3U : 2U)) return nrc::kIncorrectMessageLength;
      out.data[2] = status::kAvailabilityMask;
      std::uint16_t n = 3;
      for (std::uint8_t i = 0; i < kDtcCount; ++i) {
        const std::uint8_t st = m.records[i].status & status::kAvailabilityMask;
        if (sub == report::kDtcByStatusMask && !matches(st, req[2])) continue;
        put_be24(out.data + n, dtc_number(i));
        out.data[n + 3] = st;
        n = static_cast<std::uint16_t>(n + 4U);
      }
      out.length = n;
      return 0;
    }
    case report::kDtcSnapshotRecordByDtcNumber: {
      if (len != 6U) return nrc::kIncorrectMessageLength;
      const std::uint8_t index = dtc_index(get_be24(req + 2));
      const std::uint8_t record = req[5];
      if (index >= kDtcCount || (record != 0x01U && record != 0xFFU)) return nrc::kRequestOutOfRange;
      const DtcRecord& r = m.records[index];
      put_be24(out.data + 2, dtc_number(index));
      out.data[5] = r.status & status::kAvailabilityMask;
      std::uint16_t n = 6;
      if (r.has_freeze_frame) {
        out.data[n++] = 0x01;  // DTCSnapshotRecordNumber
        out.data[n++] = 0x01;  // DTCSnapshotRecordNumberOfIdentifiers
        put_be16(out.data + n, did::kFreezeFrame);
        n = static_cast<std::uint16_t>(n + 2U);
        n = static_cast<std::uint16_t>(n + encode_freeze_frame(r.freeze_frame, out.data + n));
      }
      out.length = n;
      return 0;
    }
    default: return nrc::kSubFunctionNotSupported;
  }
}
static_assert(3U + 4U * kDtcCount <= kMaxResponse, "reportDTCByStatusMask must fit a response");
static_assert(8U + 2U + kFreezeFrameBytes <= kMaxResponse, "a snapshot record must fit a response");

/// ClearDiagnosticInformation: group 0xFFFFFF (every DTC) or one DTC number. Returns the NRC, 0
/// when positive. Cost: O(kDtcCount).
inline std::uint8_t clear_dtc(DtcMemory& m, const std::uint8_t* req, std::uint16_t len,
                              Response& out) noexcept {
  if (len != 4U) return nrc::kIncorrectMessageLength;
  const std::uint32_t group = get_be24(req + 1);
  if (group == 0xFFFFFFU) {
    for (DtcRecord& r : m.records) clear_record(r);
  } else {
    const std::uint8_t index = dtc_index(group);
    if (index >= kDtcCount) return nrc::kRequestOutOfRange;
    clear_record(m.records[index]);
  }
  control::count_up(m.clears);
  out.length = 1;
  return 0;
}

/// ControlDTCSetting (extended session only): 0x01 on, 0x02 off. Returns the NRC, 0 when
/// positive. Cost: O(1).
inline std::uint8_t control_dtc_setting(Server& s, const std::uint8_t* req, std::uint16_t len,
                                        Response& out) noexcept {
  if (len < 2U) return nrc::kIncorrectMessageLength;
  const std::uint8_t sub = static_cast<std::uint8_t>(req[1] & 0x7FU);
  if (sub != 0x01U && sub != 0x02U) return nrc::kSubFunctionNotSupported;
  // The optional DTCSettingControlOptionRecord may only name every DTC (0xFFFFFF).
  if (len != 2U && !(len == 5U && get_be24(req + 2) == 0xFFFFFFU)) {
    return len == 5U ? nrc::kRequestOutOfRange : nrc::kIncorrectMessageLength;
  }
  s.dtc_setting_on = sub == 0x01U;
  out.data[1] = sub;
  out.length = 2;
  return 0;
}
}  // namespace detail

/// Ends a non-default session that has had no request for S3server (5 s) at `now_us`.
/// Returns nothing. Cost: O(1).
inline void expire_session(Server& s, std::uint64_t now_us) noexcept {
  if (s.session != Session::default_session && now_us - s.last_request_us > kS3ServerUs) {
    detail::to_default_session(s);
    control::count_up(s.counters.session_timeouts);
  }
}

/// Handles one whole request (`len` ≥ 1 bytes of `req`, `functional` if functionally addressed)
/// at `now_us`, against the DTC memory `m` and the ECU's live values `e`. Checks in the order
/// of ISO 14229-1 Figure 5: the service (0x11), the session (0x7F), the length (0x13), the
/// sub-function (0x12, 0x7E), conditions (0x22), the data (0x31). Returns true if `out` holds a
/// response to send: false for an empty request, a positive response with suppressPosRsp, and
/// the NRCs a functional request gets none for. An accepted ECUReset sets
/// Server::reset_requested (the host resets after the response is out).
/// Cost: O(kDtcCount) at most (ReadDTCInformation, ClearDiagnosticInformation).
inline bool handle_request(Server& s, DtcMemory& m, const EcuData& e, const std::uint8_t* req,
                           std::uint16_t len, bool functional, std::uint64_t now_us,
                           Response& out) noexcept {
  out.length = 0;
  if (len == 0U || req == nullptr || len > kMaxRequest) return false;
  control::count_up(s.counters.requests);
  if (functional) control::count_up(s.counters.functional_requests);
  s.last_request_us = now_us;
  const std::uint8_t service = req[0];
  bool has_sub = true;
  std::uint8_t code = 0;
  switch (service) {
    case sid::kDiagnosticSessionControl: code = detail::session_control(s, req, len, out); break;
    case sid::kEcuReset: code = detail::ecu_reset(s, e, req, len, out); break;
    case sid::kTesterPresent:
      if (len != 2U) {
        code = nrc::kIncorrectMessageLength;
      } else if ((req[1] & 0x7FU) != 0U) {
        code = nrc::kSubFunctionNotSupported;
      } else {
        out.data[1] = 0x00;
        out.length = 2;
      }
      break;
    case sid::kReadDataByIdentifier:
      has_sub = false;
      code = detail::read_data(s, e, req, len, out);
      break;
    case sid::kReadDtcInformation:
      has_sub = false;  // its sub-functions have no suppressPosRsp bit (ISO 14229-1 11.3)
      code = detail::read_dtc(m, req, len, out);
      break;
    case sid::kClearDiagnosticInformation:
      has_sub = false;
      code = detail::clear_dtc(m, req, len, out);
      break;
    case sid::kControlDtcSetting:
      code = s.session == Session::extended_session
                 ? detail::control_dtc_setting(s, req, len, out)
                 : nrc::kServiceNotSupportedInActiveSession;
      break;
    default:
      has_sub = false;
      code = nrc::kServiceNotSupported;
      break;
  }
  if (code != 0U) {
    if (functional && detail::suppressed_for_functional(code)) {
      control::count_up(s.counters.suppressed);
      out.length = 0;
      return false;
    }
    detail::negative(out, service, code);
    control::count_up(s.counters.negative_responses);
    return true;
  }
  if (has_sub && len >= 2U && (req[1] & kSuppressPositiveResponse) != 0U) {
    control::count_up(s.counters.suppressed);
    out.length = 0;
    return false;
  }
  out.data[0] = static_cast<std::uint8_t>(service + sid::kPositiveOffset);
  control::count_up(s.counters.positive_responses);
  return true;
}

}  // namespace hhv::uds
