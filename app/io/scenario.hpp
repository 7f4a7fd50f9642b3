// The scenario YAML of the contract (data/scenarios/*.yaml) as a plain struct, in the units of
// the file (mm, deg, N, N/m, Hz). Keys missing from the file take the paper's Section IV values.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "registration/observation.hpp"
#include "registration/registration.hpp"

namespace sram::app {

struct Scenario {
  std::string name = "scenario";       // file stem
  std::string path;                    // the YAML file itself ("" when built in code)

  // part
  std::string part_dxf;                // absolute or relative to the YAML's folder (resolved)
  int part_index = -1;                 // -1: the largest part of the drawing
  double part_thickness_mm = 0;        // sheet thickness: the camera sees the top face's edge this high
  std::array<double, 3> nominal_pose{0, 0, 0};  // x_mm, y_mm, theta_deg

  std::array<double, 4> truth_rho{2, 1, 4, -2};   // dx mm, dy mm, theta deg, dr mm

  std::string prior_source = "config";            // config | vision
  std::array<double, 4> prior_rho0{0, 0, 0, 0};
  std::array<double, 4> prior_P0_sigma{3, 3, 3, 2};  // mm, mm, deg, mm

  double tool_diameter_mm = 11.1125;
  double tool_stiffness_N_per_m = 20000;
  double tool_stiffness_error = 0.2;
  double tool_radius_tolerance_mm = 2.0;          // 1 sigma of the tool radius prior (vision seed)

  double force_desired_N = 3;
  double feed_mm_per_s = 20;
  double spindle_rpm = 5000;
  double noise_amplitude_N = 5;
  double white_noise_N = 0.2;                     // std of white force noise at the controller rate
  double lead_in_mm = 8;                          // approach from outside along the normal
  double overlap_mm = 30;                         // path beyond one full lap
  double start_fraction = 0.0;                    // where on the outer loop the lap starts [0, 1)

  double robot_repeatability_mm = 0.0;            // std of Gaussian noise on where the tool really is
  // std (per axis) of the noise on the tool position the robot reports: the measurement noise the
  // paper's S_i = diag(0.1^2, 0.1^2) mm^2 stands for (kinematic and encoder error, edge roughness).
  double position_noise_mm = 0.1;

  double controller_rate_hz = 1000;
  double m_a = 2, b_a = 300, k_a = 0;             // kg, N s/m, N/m

  double sram_rate_hz = 25;
  std::array<double, 2> S_sigma_mm{0.1, 0.1};
  double sigma_a0_mm = 3, sigma_a_min_mm = 0.01, j_a = 0.5;
  std::string contact_model = "exact";            // paper | exact
  double compliance_rel_sigma = -1;              // consider sigma of 1/k_t; < 0: |tool.stiffness_error|
  double filter_cutoff_hz = 15;                   // anti-alias low-pass of the point accumulator
  double contact_threshold_N = 1.0;               // filtered force that counts as contact
  // Bounded cost: beyond window + fold observations the oldest `fold` are folded into a prior.
  int window_observations = 500;
  int fold_observations = 250;
  std::string robust_loss = "none";               // none | huber | cauchy | geman_mcclure (robust_loss.hpp)
  double robust_k = 1.345;                        // sigmas of S_i
  // issue 12: estimator
  double gate_probability = 0;                    // innovation gate (chi-square probability); 0 = off
  int gate_max_consecutive = 25;                  // rejections in a row before re-admission
  double wear_rate_mm_per_m = 0;                  // tool wear the estimator expects (sets the random walk)
  double wear_process_sigma_mm_per_sqrt_m = -1;   // dr random walk; < 0: derived from wear_rate_mm_per_m
  bool wear_rate_state = true;                    // with wear_rate_mm_per_m > 0: the rate is a state
  double wear_rate_sigma_mm_per_m = -1;           // its prior 1-sigma; < 0: wear_rate_mm_per_m (100%)
  double wear_rate_walk_mm_per_m_per_sqrt_m = -1; // its random walk; < 0: rate sigma / sqrt(100 m)
  bool mismatch_detector = true;                  // model-mismatch detector in summary.json
  double mismatch_false_alarm = 0.01;             // probability of any alarm on a consistent lap
  double mismatch_min_size_mm = 0.02;             // smaller offsets are not reported

  std::string camera_yaml;                        // vision: camera file (resolved), "" = default camera
  // Uncertainty of the camera-to-robot registration (hand-eye calibration), added to the located
  // pose's covariance when it seeds SRAM: the image fit alone does not know it.
  double camera_extrinsics_sigma_mm = 0.1;
  double camera_extrinsics_sigma_deg = 0.05;

  // Compliance identification (issue 12): a static push at two force levels before the lap.
  bool probe_enabled = false;
  std::array<double, 2> probe_forces_N{1.5, 6.0};
  double probe_settle_s = 0.3;                    // per level, before samples are kept
  double probe_hold_s = 2.0;                      // per level, samples averaged

  // issue 12: simulator (field realism: burrs, as-made parts, tool wear, contact, robot; all off
  // by default) and SRAM-D-style process control (modulation.*, off by default).
  double burrs_density = 0;                       // burrs.density: fraction of the edge (0: none)
  double burrs_height_min_mm = 0.1, burrs_height_max_mm = 0.5;   // burrs.height_*: peak, uniform
  double burrs_length_min_mm = 2, burrs_length_max_mm = 10;      // burrs.length_*: uniform
  double burrs_removal_mm_per_N_s = 4;            // burrs.removal_mm_per_N_s: cutting-model kappa
  double burrs_cell_mm = 0.1;                     // burrs.cell_mm: resolution along the edge
  double as_made_offset_mm = 0;                   // part.as_made.offset_mm: whole outline, outward
  int as_made_feature = -1;                       // part.as_made.feature_offset.primitive (-1: none)
  double as_made_feature_offset_mm = 0;           // part.as_made.feature_offset.offset_mm
  double tool_wear_mm_per_m = 0;                  // tool.wear_mm_per_m: radius lost per m machined
  double tool_wear_mm_per_mm2 = 0;                // tool.wear_mm_per_mm2: per mm^2 of burr removed
  std::string contact_law = "linear";             // contact.model: linear | hertz (the TRUE contact)
  double contact_reference_interference_mm = 0.15;  // contact.reference_interference_mm (hertz)
  double contact_friction_mu = 0;                 // contact.friction_mu: tangential / normal force
  int robot_lag_cycles = 0;                       // robot.lag_cycles: pure delay of the command
  double robot_tracking_tau_s = 0;                // robot.tracking_tau_s: first-order lag (0: none)
  double robot_stiffness_N_per_m = 0;             // robot.stiffness_N_per_m: compliance (0: rigid)
  int path_laps = 1;                              // path.laps: full laps before process.overlap_mm
  bool feed_modulation = false;                   // modulation.feed.enabled
  double feed_min_fraction = 0.3;                 // modulation.feed.min_fraction of the nominal feed
  double feed_sigma_ref_mm = 0.5;                 // modulation.feed.sigma_ref_mm: sigma_a that halves it
  double feed_corner_mm = 5;                      // modulation.feed.corner_mm: 1 / (1 + corner kappa)
  double feed_lookahead_mm = 5;                   // modulation.feed.lookahead_mm: corners seen ahead
  double feed_force_threshold_N = 1;              // modulation.feed.force_threshold_N above f_d
  double feed_force_gain_per_N = 0.5;             // modulation.feed.force_gain_per_N
  double feed_rate_down_per_s = 5, feed_rate_up_per_s = 1;  // modulation.feed.rate_*_per_s
  bool spring_modulation = false;                 // modulation.spring.enabled
  double spring_k_max_N_per_m = 20000;            // modulation.spring.k_max_N_per_m
  double spring_sigma0_mm = 0.05;                 // modulation.spring.sigma0_mm (-1: sram.sigma_a0_mm)

  unsigned seed = 1;
};

/// Reads the YAML file, applies `overrides` ("dotted.key=value", YAML syntax for the value) and
/// checks every value. Throws InputError naming the file and the key on any problem.
Scenario load_scenario(const std::string& yaml_path, const std::vector<std::string>& overrides = {});
/// The same from the YAML text in memory; `yaml_path` names it in errors and is the folder that
/// relative part.dxf / camera.file resolve against (the file is not read).
Scenario parse_scenario(const std::string& text, const std::string& yaml_path,
                        const std::vector<std::string>& overrides = {});

/// The scenario as YAML text with every key of Scenario (full double precision), so that
/// load_scenario of the text gives the same scenario back. part.dxf and camera.file are written
/// as given in s.part_dxf and s.camera_yaml.
std::string scenario_yaml(const Scenario& s);

/// The estimator's configuration implied by the scenario (assumed k_t, P0, S_i, model; rad inside).
RegistrationConfig registration_config(const Scenario& s);

/// Converts between the contract's units (deg) and the estimator's (rad) for rho and P.
Vec4 rho_from_deg(const std::array<double, 4>& rho_deg);
std::array<double, 4> rho_to_deg(const Vec4& rho);
Mat4 covariance_to_deg(const Mat4& P_rad);
Mat4 covariance_from_sigma_deg(const std::array<double, 4>& sigma_deg);

}  // namespace sram::app
