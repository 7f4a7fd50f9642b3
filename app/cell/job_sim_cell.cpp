#include "app/cell/job_sim_cell.hpp"

#include <Eigen/Geometry>
#include <random>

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

CellDevices in_process_sim_cell(const Scenario& job, const InProcessSimOptions& options) {
  const Part part = load_part(job.part_dxf, job.part_index);
  const SimulationSetup setup = prepare_simulation(job, part);
  SimCellConfig cfg = sim_cell_config(setup, job.seed);
  cfg.world.part_in_table = {job.nominal_pose[0], job.nominal_pose[1], job.nominal_pose[2] * M_PI / 180.0};
  cfg.robot.lag_cycles = options.robot_lag_cycles;
  cfg.physics_on_path_time = false;  // the live loop's clock
  const Mat2 R = Eigen::Rotation2Dd(cfg.world.part_in_table.theta_rad).toRotationMatrix();
  RobotPose initial;
  const Vec2 start = R * setup.path.front().p + Vec2(job.nominal_pose[0], job.nominal_pose[1]);
  initial.position_mm = Eigen::Vector3d(start.x(), start.y(), 0.0);
  auto cell = std::make_shared<SimCell>(setup.truth, cfg, initial);
  if (options.on_created) options.on_created(*cell);

  CellDevices d;
  const std::shared_ptr<TwinFaults> faults = options.faults ? options.faults : std::make_shared<TwinFaults>();
  d.robot = std::make_unique<RobotRef>(cell->robot(), faults);
  d.force_sensor = std::make_unique<ForceSensorRef>(cell->force_sensor(), faults);
  d.keep_alive.push_back(faults);
  d.camera_model = scenario_camera(job, part);
  RenderOptions render;
  render.seed = job.seed;
  d.camera = std::make_unique<SimCamera>(d.camera_model, std::vector<Part>{part},
                                         std::vector<Eigen::Vector3d>{true_table_pose(job, setup.rho_true)}, render);
  d.safety = options.safety;
  d.stepper = cell.get();
  d.cell_name = "sim (in-process)";
  d.simulated = true;
  d.keep_alive.push_back(cell);
  return d;
}

}  // namespace sram::app
