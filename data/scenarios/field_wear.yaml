# issue 12: a ~10-minute job (20 laps of the paper part at 20 mm/s, 12.1 m of edge) with tool wear
# of 0.1 mm over the job: the TRUE tool radius shrinks by tool.wear_mm_per_m per metre machined.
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
  wear_mm_per_m: 0.0083       # 0.1 mm over 12.1 m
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
  # 100 Hz, not the paper's 25: at lap 2's start dr is the end point of a line fitted to one lap,
  # and at 25 Hz its sigma (0.0043 mm, the batch bound; 0.0050 with the probe's stiffness error)
  # puts 0.01 mm at 2 sigma. The controller's 1 kHz positions carry independent noise (the
  # robot.position_noise_mm the probe also averages), so 4 contacts per 40 ms instead of 1 give
  # 4 times the information; the window and the fold chunk scale with the rate so that they still
  # span about a lap (README, Estimator in the field).
  rate_hz: 100
  window_observations: 2000
  fold_observations: 1000
  S_sigma_mm: [0.1, 0.1]
  sigma_a0_mm: 3
  sigma_a_min_mm: 0.01
  j_a: 0.5
  contact_model: exact
  filter_cutoff_hz: 15
  contact_threshold_N: 1.0
  wear_rate_mm_per_m: 0.0083  # the wear the process is expected to do: dr is a random walk (issue 12)
path:
  laps: 20                    # full laps (then process.overlap_mm more)
camera:
  file: ../cameras/overhead.yaml
probe:
  enabled: true               # compliance identification: removes the 20% stiffness error's dr bias
  forces_N: [1.5, 6.0]
  settle_s: 0.3
  hold_s: 2.0
seed: 1
