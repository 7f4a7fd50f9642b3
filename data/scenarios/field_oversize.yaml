# issue 12: the paper scenario on a part cut 0.1 mm oversize on one feature: the semicircular end
# (piece 1 of the outer loop, radius 60 mm) is made with radius 60.1 mm about the same centre,
# standing 0.1 mm proud of the drawing, with a 0.1 mm step where it meets the straight edges.
part:
  dxf: ../parts/paper_part.dxf
  nominal_pose: {x_mm: -100.0, y_mm: -60.0, theta_deg: 0.0}   # part centred under the camera
  as_made:
    feature_offset: {primitive: 1, offset_mm: 0.1}   # the semicircle, 0.1 mm proud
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
camera:
  file: ../cameras/overhead.yaml
seed: 1
