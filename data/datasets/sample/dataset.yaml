# Recorded by `sram simulate --record` (scenario sample). Units: mm, deg, N, N/m, Hz.
part:
  dxf: part.dxf
  nominal_pose: {x_mm: 220, y_mm: 160, theta_deg: 15}
truth:
  rho: [1.2, -0.80000000000000004, 2.5, -0.40000000000000002]
prior:
  source: vision
  rho0: [0, 0, 0, 0]
  P0_sigma: [3, 3, 3, 2]
tool:
  diameter_mm: 11.112500000000001
  stiffness_N_per_m: 20000
  stiffness_error: 0.20000000000000001
  radius_tolerance_mm: 2
process:
  force_desired_N: 3
  feed_mm_per_s: 20
  spindle_rpm: 5000
  noise_amplitude_N: 5
  white_noise_N: 0.20000000000000001
  lead_in_mm: 8
  overlap_mm: 40
  start_fraction: 0
robot:
  repeatability_mm: 0
  position_noise_mm: 0.10000000000000001
controller:
  rate_hz: 1000
  m_a: 2
  b_a: 300
  k_a: 0
sram:
  rate_hz: 25
  S_sigma_mm: [0.10000000000000001, 0.10000000000000001]
  sigma_a0_mm: 3
  sigma_a_min_mm: 0.01
  j_a: 0.5
  contact_model: exact
  window_observations: 500
  fold_observations: 250
  compliance_rel_sigma: -1
  filter_cutoff_hz: 15
  contact_threshold_N: 1
camera:
  file: cam0/sensor.yaml
  extrinsics_sigma_mm: 0.10000000000000001
  extrinsics_sigma_deg: 0.050000000000000003
seed: 3
