image_width: 1280
image_height: 1024
camera_name: overhead
camera_matrix:
  rows: 3
  cols: 3
  data: [3333.3333333333335, 0, 639.5, 0, 3333.3333333333335, 511.5, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [-0.080000000000000002, 0.029999999999999999, 0, 0, 0]
table_extrinsics:
  rvec: [3.1415926535897931, 0, 0]
  tvec_mm: [-0, 0, 1000]
  # rvec (rad), tvec (mm) covariance of the table PnP: a 9x6 board of 25 mm at the table
  # origin, corners to 0.1 px (tests/calib/test_pnp_covariance.cpp prints it)
  covariance: [1.676270e-06, -1.495372e-12, 1.200052e-13, 6.530850e-12, 3.049708e-06, 1.243450e-09, -1.495372e-12, 6.906888e-09, 2.087454e-13, -5.746637e-13, -2.824613e-12, 1.950017e-11, 1.200052e-13, 2.087454e-13, 1.977694e-06, 5.234943e-06, -4.543255e-12, 2.181195e-09, 6.530850e-12, -5.746637e-13, 5.234943e-06, 3.063777e-05, -6.607679e-13, 6.181498e-09, 3.049708e-06, -2.824613e-12, -4.543255e-12, -6.607679e-13, 2.231688e-05, 2.352578e-09, 1.243450e-09, 1.950017e-11, 2.181195e-09, 6.181498e-09, 2.352578e-09, 2.807393e-03]
rms_reprojection_error_px: 0
