#include "app/cell/job_sim_cell.hpp"

#include <Eigen/Geometry>
#include <random>

#include "app/cell/device_factory.hpp"
#include "app/cell/sim_peers.hpp"
#include "app/io/part_loader.hpp"
#include "app/sim/simulation.hpp"
#include "app/sim/vision_seed.hpp"
#include "control/sim/sim_devices.hpp"
#include "vision/devices/sim_camera.hpp"

namespace sram::app {
namespace {

// The cell's robot and force sensor are the SimCell's members; these forward to them, with the
// injected faults applied on the way.
class RobotRef final : public Robot {
 public:
  RobotRef(Robot& r, std::shared_ptr<TwinFaults> f) : r_(r), f_(std::move(f)) {}
  bool read(RobotPose& feedback) override {
    if (f_->robot_silent.load()) {
      RobotPose ignored;
      r_.read(ignored);
      return false;
    }
    if (!r_.read(feedback)) return false;
    late_ += f_->late_per_read.load();
    feedback.position_mm.x() += f_->feedback_offset_x_mm.load();
    feedback.position_mm.y() += f_->feedback_offset_y_mm.load();
    last_ns_ = feedback.stamp_ns;
    return true;
  }
  void write(const RobotPose& command) override { r_.write(command); }
  int64_t last_feedback_ns() const override { return last_ns_; }
  RobotCounters counters() const override {
    RobotCounters c = r_.counters();
    c.late_replies += late_;
    return c;
  }
  std::string name() const override { return r_.name(); }

 private:
  Robot& r_;
  std::shared_ptr<TwinFaults> f_;
  int64_t last_ns_ = 0;
  uint64_t late_ = 0;
};

class ForceSensorRef final : public ForceSensor {
 public:
  ForceSensorRef(ForceSensor& s, std::shared_ptr<TwinFaults> f) : s_(s), f_(std::move(f)) {}
  bool read(ForceSample& out) override {
    ForceSample in;
    if (!s_.read(in)) return false;
    if (f_->force_silent.load()) return false;
    lost_ += f_->force_lost_per_read.load();
    const double k = f_->force_zero.load() ? 0.0 : f_->force_scale.load();
    in.force_N *= k;
    in.torque_Nm *= k;
    in.status |= f_->force_status.load();
    if (in.status != 0) ++faults_;
    out = in;
    return true;
  }
  void tare() override { s_.tare(); }
  ForceSensorCounters counters() const override {
    ForceSensorCounters c = s_.counters();
    c.lost += lost_;
    c.faults += faults_;
    return c;
  }
  std::string name() const override { return s_.name(); }

 private:
  ForceSensor& s_;
  std::shared_ptr<TwinFaults> f_;
  uint64_t lost_ = 0, faults_ = 0;
};

}  // namespace

namespace {

// The renderer as the cell's camera: the TRUE part where the truth puts it.
SimTwins camera_twin(const Scenario& job, const Part& part, const SimulationSetup& setup) {
  SimTwins t;
  const CameraModel model = scenario_camera(job, part);
  t.camera_model = [model](const CellConfig&) { return model; };
  const Eigen::Vector3d pose = true_table_pose(job, setup.rho_true);
  t.camera = [model, part, pose, seed = job.seed, thickness_mm = job.part_thickness_mm](const CellConfig&) -> std::unique_ptr<CameraDevice> {
    RenderOptions render;
    render.seed = seed;
    render.height_mm = thickness_mm;  // a thick part's top face: the job's locate reads it there
    return std::make_unique<SimCamera>(model, std::vector<Part>{part}, std::vector<Eigen::Vector3d>{pose}, render);
  };
  return t;
}

// The path's first point in the table frame: where a simulated robot starts.
Vec2 path_start_table(const Scenario& job, const SimulationSetup& setup) {
  const Mat2 R = Eigen::Rotation2Dd(job.nominal_pose[2] * M_PI / 180.0).toRotationMatrix();
  return R * setup.path.front().p + Vec2(job.nominal_pose[0], job.nominal_pose[1]);
}

}  // namespace

CellDevices in_process_sim_cell(const Scenario& job, const InProcessSimOptions& options) {
  const Part part = load_part(job.part_dxf, job.part_index);
  const SimulationSetup setup = prepare_simulation(job, part);
  SimCellConfig cfg = sim_cell_config(setup, job.seed);
  cfg.world.part_in_table = {job.nominal_pose[0], job.nominal_pose[1], job.nominal_pose[2] * M_PI / 180.0};
  cfg.robot.lag_cycles = options.robot_lag_cycles;
  cfg.physics_on_path_time = false;  // the live loop's clock
  RobotPose initial;
  const Vec2 start = path_start_table(job, setup);
  initial.position_mm = Eigen::Vector3d(start.x(), start.y(), 0.0);
  auto cell = std::make_shared<SimCell>(setup.truth, cfg, initial);
  if (options.on_created) options.on_created(*cell);

  const std::shared_ptr<TwinFaults> faults = options.faults ? options.faults : std::make_shared<TwinFaults>();
  SimTwins twins = camera_twin(job, part, setup);
  twins.robot = [cell, faults](const CellConfig&) -> std::unique_ptr<Robot> {
    return std::make_unique<RobotRef>(cell->robot(), faults);
  };
  twins.force_sensor = [cell, faults](const CellConfig&) -> std::unique_ptr<ForceSensor> {
    return std::make_unique<ForceSensorRef>(cell->force_sensor(), faults);
  };
  CellConfig c;   // every driver sim: the twins
  c.robot.driver = c.force_sensor.driver = c.camera.driver = "sim";
  CellDevices d = open_devices(c, twins);
  d.safety = options.safety;
  d.stepper = cell.get();
  d.cell_name = "sim (in-process)";
  d.simulated = true;
  d.keep_alive.push_back(faults);
  d.keep_alive.push_back(cell);
  return d;
}

CellDevices protocol_sim_cell(const Scenario& job, const ProtocolSimOptions& options) {
  const Part part = load_part(job.part_dxf, job.part_index);
  const SimulationSetup setup = prepare_simulation(job, part);
  const SimCellConfig sim = sim_cell_config(setup, job.seed);
  SimWorldConfig wc = sim.world;
  wc.part_in_table = {job.nominal_pose[0], job.nominal_pose[1], job.nominal_pose[2] * M_PI / 180.0};
  // Sampled on the Net F/T peer's thread only (SimWorld is not thread-safe).
  auto world = std::make_shared<SimWorld>(setup.truth, wc);
  const std::shared_ptr<PeerFaults> faults = options.faults ? options.faults : std::make_shared<PeerFaults>();

  CellConfig base = options.cell;
  base.robot.driver = "egm";
  base.force_sensor.driver = "netft";
  const Vec2 start = path_start_table(job, setup);
  base.robot.start_pose = {start.x(), start.y(), 0.0, 1, 0, 0, 0};
  // The physics at the simulated robot's ACTUAL tool centre (where the tool really is, lagging
  // its command), along the true contact normal, as a real sensor sees it.
  ContactCallback contact = [world, faults](const Eigen::Vector3d& tool_mm, const Eigen::Quaterniond&, int64_t t_ns) {
    const ForceSample f = world->sense(tool_mm, static_cast<double>(t_ns) * 1e-9);
    Wrench w;
    const double k = faults->force_zero.load(std::memory_order_relaxed) ? 0.0 : faults->force_scale.load(std::memory_order_relaxed);
    w.force_N = k * f.force_N;
    w.torque_Nm = k * f.torque_Nm;
    const double push = faults->force_push_N.load(std::memory_order_relaxed);
    if (push != 0.0) {  // along the contact normal (part -> tool centre), table frame
      const Vec2 n = world->to_table(world->last_contact().contact_normal) - world->to_table(Vec2::Zero());
      w.force_N.head<2>() += push * n;
    }
    w.force_N.z() += faults->force_offset_z_N.load(std::memory_order_relaxed);
    return w;
  };
  std::shared_ptr<SimPeers> peers = start_sim_peers(base, contact, sim.robot.position_noise_mm, job.seed);
  CellConfig cell = peers->cell;
  CellDevices d = open_devices(cell, camera_twin(job, part, setup));
  d.cell_name = options.cell.path.empty() ? "sim (EGM + Net F/T on 127.0.0.1)"
                                          : d.cell_name + " (simulated EGM + Net F/T on 127.0.0.1)";
  d.simulated = true;
  if (options.on_created) {
    ProtocolSimHandles h;
    h.peers = peers.get();
    h.robot = dynamic_cast<EgmDriver*>(d.robot.get());
    h.force_sensor = dynamic_cast<NetFtDriver*>(d.force_sensor.get());
    options.on_created(h);
  }
  d.keep_alive.push_back(world);
  d.keep_alive.push_back(faults);
  d.keep_alive.push_back(peers);
  return d;
}

}  // namespace sram::app
