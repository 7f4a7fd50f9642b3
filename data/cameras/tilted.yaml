image_width: 1440
image_height: 1080
camera_name: tilted
camera_matrix:
  rows: 3
  cols: 3
  data: [3476.5873015873012, 0, 730.79999999999995, 0, 3483.5404761904761, 531.60000000000002, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.25, 0.12, 0.001, -0.00080000000000000004, -0.02]
table_extrinsics:
  rvec: [2.8692821507300095, 0.012548358745025552, -0.092058628895041808]
  tvec_mm: [0, -2.8421709430404007e-14, 936.00213674969768]
rms_reprojection_error_px: 0
