#include "control/devices/egm_codec.hpp"

#include <cmath>

#include "control/devices/egm.pb.h"   // generated (build/generated)

namespace sram::egm {
namespace {

void to_proto(const Pose& p, abb::egm::EgmPose* out) {
  auto* pos = out->mutable_pos();
  pos->set_x(p.position_mm.x());
  pos->set_y(p.position_mm.y());
  pos->set_z(p.position_mm.z());
  auto* q = out->mutable_orient();
  q->set_u0(p.orientation.w());
  q->set_u1(p.orientation.x());
  q->set_u2(p.orientation.y());
  q->set_u3(p.orientation.z());
}

bool from_proto(const abb::egm::EgmPose& in, Pose& out, const char* what, std::string* error) {
  auto fail = [&](const std::string& why) {
    if (error) *error = std::string(what) + ": " + why;
    return false;
  };
  if (!in.has_pos()) return fail("no pos");
  if (!in.has_orient()) return fail("no orient");
  const auto& p = in.pos();
  const auto& q = in.orient();
  Eigen::Vector3d pos(p.x(), p.y(), p.z());
  Eigen::Quaterniond quat(q.u0(), q.u1(), q.u2(), q.u3());
  if (!pos.allFinite() || !quat.coeffs().allFinite()) return fail("not finite");
  double n = quat.norm();
  if (std::abs(n - 1.0) > 0.01) return fail("quaternion norm " + std::to_string(n) + " is not 1");
  out.position_mm = pos;
  out.orientation = quat.normalized();
  return true;
}

bool parse(google::protobuf::MessageLite& m, const uint8_t* data, size_t size, const char* what, std::string* error) {
  if (!data || size == 0 || size > (1u << 20) || !m.ParseFromArray(data, static_cast<int>(size))) {
    if (error) *error = std::string("not a valid ") + what + " message (" + std::to_string(size) + " bytes)";
    return false;
  }
  return true;
}

}  // namespace

std::string encode_robot(const RobotMessage& m) {
  abb::egm::EgmRobot r;
  r.mutable_header()->set_seqno(m.seqno);
  r.mutable_header()->set_tm(m.tm_ms);
  r.mutable_header()->set_mtype(abb::egm::EgmHeader::MSGTYPE_DATA);
  to_proto(m.feedback, r.mutable_feedback()->mutable_cartesian());
  if (m.has_planned) to_proto(m.planned, r.mutable_planned()->mutable_cartesian());
  r.mutable_motorstate()->set_state(m.motors_on ? abb::egm::EgmMotorState::MOTORS_ON : abb::egm::EgmMotorState::MOTORS_OFF);
  r.mutable_mcistate()->set_state(m.mci_running ? abb::egm::EgmMCIState::MCI_RUNNING : abb::egm::EgmMCIState::MCI_STOPPED);
  return r.SerializeAsString();
}

bool decode_robot(const uint8_t* data, size_t size, RobotMessage& out, std::string* error) {
  abb::egm::EgmRobot r;
  if (!parse(r, data, size, "EgmRobot", error)) return false;
  if (!r.has_header() || !r.header().has_seqno()) {
    if (error) *error = "EgmRobot: no header.seqno";
    return false;
  }
  // EgmSensor has the same wire layout (its planned is field 2 like feedBack): the header's
  // message type tells them apart. A controller sends MSGTYPE_DATA.
  if (r.header().mtype() == abb::egm::EgmHeader::MSGTYPE_CORRECTION ||
      r.header().mtype() == abb::egm::EgmHeader::MSGTYPE_PATH_CORRECTION) {
    if (error) *error = "EgmRobot: header.mtype is a sensor's correction, not robot data (feedBack expected)";
    return false;
  }
  if (!r.has_feedback() || !r.feedback().has_cartesian()) {
    if (error) *error = "EgmRobot: no feedBack.cartesian";
    return false;
  }
  RobotMessage m;
  m.seqno = r.header().seqno();
  m.tm_ms = r.header().tm();
  if (!from_proto(r.feedback().cartesian(), m.feedback, "EgmRobot feedBack.cartesian", error)) return false;
  if (r.has_planned() && r.planned().has_cartesian()) {
    if (!from_proto(r.planned().cartesian(), m.planned, "EgmRobot planned.cartesian", error)) return false;
    m.has_planned = true;
  }
  m.motors_on = r.has_motorstate() && r.motorstate().state() == abb::egm::EgmMotorState::MOTORS_ON;
  m.mci_running = r.has_mcistate() && r.mcistate().state() == abb::egm::EgmMCIState::MCI_RUNNING;
  out = m;
  return true;
}

std::string encode_sensor(const SensorMessage& m) {
  abb::egm::EgmSensor s;
  s.mutable_header()->set_seqno(m.seqno);
  s.mutable_header()->set_tm(m.tm_ms);
  s.mutable_header()->set_mtype(abb::egm::EgmHeader::MSGTYPE_CORRECTION);
  to_proto(m.planned, s.mutable_planned()->mutable_cartesian());
  return s.SerializeAsString();
}

bool decode_sensor(const uint8_t* data, size_t size, SensorMessage& out, std::string* error) {
  abb::egm::EgmSensor s;
  if (!parse(s, data, size, "EgmSensor", error)) return false;
  if (!s.has_header() || !s.header().has_seqno()) {
    if (error) *error = "EgmSensor: no header.seqno";
    return false;
  }
  if (s.header().mtype() == abb::egm::EgmHeader::MSGTYPE_DATA) {
    if (error) *error = "EgmSensor: header.mtype is robot data, not a correction";
    return false;
  }
  if (!s.has_planned() || !s.planned().has_cartesian()) {
    if (error) *error = "EgmSensor: no planned.cartesian";
    return false;
  }
  SensorMessage m;
  m.seqno = s.header().seqno();
  m.tm_ms = s.header().tm();
  if (!from_proto(s.planned().cartesian(), m.planned, "EgmSensor planned.cartesian", error)) return false;
  out = m;
  return true;
}

}  // namespace sram::egm
