// ABB EGM decoders (control/devices/egm_codec): any bytes are refused or give finite poses with a
// unit quaternion, which survive a re-encode.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "control/devices/egm_codec.hpp"

namespace {

void check(const sram::egm::Pose& p) {
  if (!p.position_mm.allFinite() || std::abs(p.orientation.norm() - 1) > 1e-9) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string error;
  sram::egm::RobotMessage m;
  if (sram::egm::decode_robot(data, size, m, &error)) {
    check(m.feedback);
    if (m.has_planned) check(m.planned);
    std::string again = sram::egm::encode_robot(m);
    sram::egm::RobotMessage m2;
    if (!sram::egm::decode_robot(reinterpret_cast<const uint8_t*>(again.data()), again.size(), m2, &error) ||
        m2.seqno != m.seqno)
      std::abort();
  }
  sram::egm::SensorMessage s;
  if (sram::egm::decode_sensor(data, size, s, &error)) check(s.planned);
  return 0;
}
