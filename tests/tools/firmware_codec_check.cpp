// Compile check: the generated codec and E2E headers under the firmware rules (C++17, no
// exceptions, no RTTI, -Werror), instantiated for float (the ECU) and double (the host).
#include "hhv/can/e2e.hpp"
#include "hhv/can/messages.hpp"

namespace {

template <typename Real>
int round_trip_every_message() {
  int failures = 0;
  for (const auto& info : hhv::can::kMessages) {
    hhv::can::visit_message_type<Real>(info.id, [&failures](auto msg) {
      hhv::can::Frame frame{};
      if (hhv::can::encode(msg, frame) != hhv::can::Status::ok) ++failures;
      if (hhv::can::decode(frame, msg) != hhv::can::Status::ok) ++failures;
    });
  }
  return failures;
}

}  // namespace

/// Referenced so the instantiations are not optimised away; never called by the tests.
int hhv_can_firmware_check_entry() {
  return round_trip_every_message<float>() + round_trip_every_message<double>();
}
