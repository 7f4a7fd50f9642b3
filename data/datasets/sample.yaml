# The scenario of the sample dataset data/datasets/sample/ (written by
#   sram simulate data/datasets/sample.yaml --record data/datasets/sample --out runs/sample):
# a small plate, one lap at the paper's process settings, the seed from the simulated camera.
# Units: mm, deg, N, N/m, Hz, s. Keys not given take the paper's Section IV values.
part:
  dxf: sample_plate.dxf
  nominal_pose: {x_mm: 220.0, y_mm: 160.0, theta_deg: 15.0}
truth:
  rho: [1.2, -0.8, 2.5, -0.4]   # dx, dy, theta_deg, dr
prior:
  source: vision
  rho0: [0, 0, 0, 0]
  P0_sigma: [3, 3, 3, 2]
process:
  overlap_mm: 40
seed: 3
