# cover_fillets: a part the estimator was not tuned on (cover_fillets), truth within the paper's P0.
part:
  dxf: ../parts/cover_fillets.dxf
  nominal_pose: {x_mm: -90, y_mm: -40, theta_deg: 0}   # part centred under the camera
truth:
  rho: [-1.5, 2.0, -2.5, 1.0]
prior:
  source: vision
camera:
  file: ../cameras/overhead.yaml
seed: 11
