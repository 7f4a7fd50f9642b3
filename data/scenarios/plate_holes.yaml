# plate_holes: the holes lie on its centre line, so its outline is symmetric for the camera
# (sram locate reports it ambiguous): seeded from the config prior.
part:
  dxf: ../parts/plate_holes.dxf
  nominal_pose: {x_mm: -80, y_mm: -50, theta_deg: -15}   # part centred under the camera
truth:
  rho: [-2.0, -2.5, -4.0, 0.8]
prior:
  source: config
camera:
  file: ../cameras/overhead.yaml
seed: 13
