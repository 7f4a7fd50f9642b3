# bracket_inch: a part the estimator was not tuned on (bracket_inch), truth within the paper's P0.
part:
  dxf: ../parts/bracket_inch.dxf
  nominal_pose: {x_mm: -50.8, y_mm: -38.1, theta_deg: 30}   # part centred under the camera
truth:
  rho: [2.5, -1.0, 3.0, -1.5]
prior:
  source: vision
camera:
  file: ../cameras/tilted.yaml
seed: 12
