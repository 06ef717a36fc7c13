// The numbers of the ECU's UDS server (ISO 14229-1): service IDs, negative response codes,
// sub-functions, sessions, the data identifiers it serves and the big-endian byte helpers.
#pragma once
#include <cstdint>

namespace hhv::uds {

/// Service identifiers of the requests this server knows (ISO 14229-1 Table 23).
namespace sid {
inline constexpr std::uint8_t kDiagnosticSessionControl = 0x10;
inline constexpr std::uint8_t kEcuReset = 0x11;
inline constexpr std::uint8_t kClearDiagnosticInformation = 0x14;
inline constexpr std::uint8_t kReadDtcInformation = 0x19;
inline constexpr std::uint8_t kReadDataByIdentifier = 0x22;
inline constexpr std::uint8_t kTesterPresent = 0x3E;
inline constexpr std::uint8_t kControlDtcSetting = 0x85;
inline constexpr std::uint8_t kNegativeResponse = 0x7F;  ///< first byte of every negative response
inline constexpr std::uint8_t kPositiveOffset = 0x40;    ///< positive response SID = request SID + this
}  // namespace sid

/// Negative response codes (ISO 14229-1 Table A.1) this server sends.
namespace nrc {
inline constexpr std::uint8_t kServiceNotSupported = 0x11;
inline constexpr std::uint8_t kSubFunctionNotSupported = 0x12;
inline constexpr std::uint8_t kIncorrectMessageLength = 0x13;  ///< ...OrInvalidFormat
inline constexpr std::uint8_t kResponseTooLong = 0x14;
inline constexpr std::uint8_t kConditionsNotCorrect = 0x22;
inline constexpr std::uint8_t kRequestOutOfRange = 0x31;
inline constexpr std::uint8_t kSubFunctionNotSupportedInActiveSession = 0x7E;
inline constexpr std::uint8_t kServiceNotSupportedInActiveSession = 0x7F;
}  // namespace nrc

/// Bit 7 of a sub-function byte: suppressPosRspMsgIndicationBit (no positive response).
inline constexpr std::uint8_t kSuppressPositiveResponse = 0x80;

/// Diagnostic sessions (DiagnosticSessionControl sub-functions) this server has.
enum class Session : std::uint8_t {
  default_session = 0x01,   ///< after power-on and reset
  extended_session = 0x03,  ///< extendedDiagnosticSession: ControlDTCSetting, hard reset
};

/// ECUReset sub-functions.
namespace reset {
inline constexpr std::uint8_t kHard = 0x01;  ///< hardReset (extended session only here)
inline constexpr std::uint8_t kKeyOffOn = 0x02;  ///< keyOffOnReset: not supported
inline constexpr std::uint8_t kSoft = 0x03;  ///< softReset (every session)
}  // namespace reset

/// ReadDTCInformation sub-functions this server has.
namespace report {
inline constexpr std::uint8_t kNumberOfDtcByStatusMask = 0x01;
inline constexpr std::uint8_t kDtcByStatusMask = 0x02;
inline constexpr std::uint8_t kDtcSnapshotRecordByDtcNumber = 0x04;
inline constexpr std::uint8_t kSupportedDtc = 0x0A;
}  // namespace report

/// DTCFormatIdentifier of reportNumberOfDTCByStatusMask: ISO 14229-1 DTC format.
inline constexpr std::uint8_t kDtcFormatIso14229 = 0x01;

/// The data identifiers this server reads (ReadDataByIdentifier), big-endian fields.
namespace did {
/// ActiveDiagnosticSessionDataIdentifier (ISO 14229-1 C.1): 1 byte, the session.
inline constexpr std::uint16_t kActiveSession = 0xF186;
/// systemSupplierECUSoftwareVersionNumber: ASCII, kSoftwareVersion (no terminator).
inline constexpr std::uint16_t kSoftwareVersion = 0xF195;
/// Calibration checksum: uint32, CRC-32/ISO-HDLC of the XCP tuning page of the calibration in
/// use (docs/uds.md), the same bytes on the float image and the double host.
inline constexpr std::uint16_t kCalibrationChecksum = 0xFD00;
/// The command: float32 α̂m sent, uint8 CmdValid.
inline constexpr std::uint16_t kCommand = 0xFD01;
/// The controller's state: uint8 EcuState, uint8 InactiveReason (the DBC's value tables).
inline constexpr std::uint16_t kControllerState = 0xFD02;
/// Accumulator state of charge: float32, 0..1 (0 outside the accumulator mode).
inline constexpr std::uint16_t kAccumulatorSoc = 0xFD03;
/// Step counters: uint32 SyncStep of the latest PLANT_SYNC, uint32 steps since reset.
inline constexpr std::uint16_t kStepCounters = 0xFD04;
/// The freeze frame of a DTC (snapshot record 0x01 only; not readable by ReadDataByIdentifier).
inline constexpr std::uint16_t kFreezeFrame = 0xFD10;
}  // namespace did

/// The software version DID 0xF195 answers (ASCII, 13 bytes).
inline constexpr char kSoftwareVersion[] = "hhv-hil 0.1.0";
inline constexpr std::uint8_t kSoftwareVersionLength = sizeof(kSoftwareVersion) - 1;

/// P2server_max and P2*server_max the DiagnosticSessionControl response announces: 50 ms (1 ms
/// resolution) and 5000 ms (10 ms resolution).
inline constexpr std::uint16_t kP2ServerMaxMs = 50;
inline constexpr std::uint16_t kP2StarServerMax10Ms = 500;
/// S3server: a non-default session without a request for this long falls back to default.
inline constexpr std::uint64_t kS3ServerUs = 5000000;

/// Writes `v` big-endian at `p` (UDS byte order). Returns nothing. Cost: O(1).
constexpr void put_be16(std::uint8_t* p, std::uint16_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v >> 8);
  p[1] = static_cast<std::uint8_t>(v);
}
/// Writes `v` big-endian at `p`. Returns nothing. Cost: O(1).
constexpr void put_be32(std::uint8_t* p, std::uint32_t v) noexcept {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (24 - 8 * i));
}
/// Reads a big-endian uint16 at `p`. Returns it. Cost: O(1).
constexpr std::uint16_t get_be16(const std::uint8_t* p) noexcept {
  return static_cast<std::uint16_t>((std::uint16_t{p[0]} << 8) | p[1]);
}
/// Reads a big-endian 24-bit value at `p` (a DTC number). Returns it. Cost: O(1).
constexpr std::uint32_t get_be24(const std::uint8_t* p) noexcept {
  return (std::uint32_t{p[0]} << 16) | (std::uint32_t{p[1]} << 8) | p[2];
}
/// Writes the 24-bit `v` big-endian at `p`. Returns nothing. Cost: O(1).
constexpr void put_be24(std::uint8_t* p, std::uint32_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v >> 16);
  p[1] = static_cast<std::uint8_t>(v >> 8);
  p[2] = static_cast<std::uint8_t>(v);
}
/// Writes the IEEE-754 bits of `v` big-endian at `p`. Returns nothing. Cost: O(1).
inline void put_be_float(std::uint8_t* p, float v) noexcept {
  std::uint32_t bits = 0;
  const auto* b = reinterpret_cast<const unsigned char*>(&v);
  static_assert(sizeof(float) == 4, "IEEE single precision");
  for (int i = 0; i < 4; ++i) bits |= std::uint32_t{b[i]} << (8 * i);  // little-endian targets
  put_be32(p, bits);
}

}  // namespace hhv::uds
