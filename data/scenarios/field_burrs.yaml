# issue 12: the paper scenario with burrs up to 0.5 mm high on 20% of the edge and the robust loss on.
# Units: mm, deg, N, N/m, Hz, s. The same seed gives the same burrs in every run.
part:
  dxf: ../parts/paper_part.dxf
  nominal_pose: {x_mm: -100.0, y_mm: -60.0, theta_deg: 0.0}   # part centred under the camera
truth:
  rho: [2, 1, 4, -2]          # dx, dy, theta_deg, dr
prior:
  source: config
  rho0: [0, 0, 0, 0]
  P0_sigma: [3, 3, 3, 2]      # mm, mm, deg, mm
tool:
  diameter_mm: 11.1125        # 7/16 in
  stiffness_N_per_m: 20000
  stiffness_error: 0.2        # the estimator assumes k_t (1 + 0.2)
  radius_tolerance_mm: 2.0    # 1 sigma of the tool radius prior (vision seed)
process:
  force_desired_N: 3
  feed_mm_per_s: 20
  spindle_rpm: 5000
  noise_amplitude_N: 5
  white_noise_N: 0.2
  lead_in_mm: 8
  overlap_mm: 30
  start_fraction: 0.05         # start on the bottom edge, 30 mm from the lower-left corner
controller:
  rate_hz: 1000
  m_a: 2                      # kg
  b_a: 300                    # N s/m
  k_a: 0                      # N/m
sram:
  rate_hz: 25
  S_sigma_mm: [0.1, 0.1]
  sigma_a0_mm: 3
  sigma_a_min_mm: 0.01
  j_a: 0.5
  contact_model: exact
  filter_cutoff_hz: 15
  contact_threshold_N: 1.0
  robust_loss: cauchy         # a burr must not bias rho (registration/robust_loss.hpp)
  robust_k: 2.0
camera:
  file: ../cameras/overhead.yaml
burrs:
  density: 0.2                # fraction of the edge covered
  height_min_mm: 0.1          # peak height, uniform per burr
  height_max_mm: 0.5
  length_min_mm: 2            # uniform per burr
  length_max_mm: 10
  removal_mm_per_N_s: 4       # cutting model: height removed per N of normal force per s
  cell_mm: 0.1
modulation:                   # SRAM-D-style process control (off here; sram process-compare switches it on)
  feed: {enabled: false, min_fraction: 0.3, sigma_ref_mm: 0.5, corner_mm: 5, lookahead_mm: 5,
         force_threshold_N: 1, force_gain_per_N: 0.5, rate_down_per_s: 5, rate_up_per_s: 1}
  spring: {enabled: false, k_max_N_per_m: 20000, sigma0_mm: 0.05}
seed: 1
