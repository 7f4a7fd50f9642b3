image_width: 1280
image_height: 1024
camera_name: camera
camera_matrix:
  rows: 3
  cols: 3
  data: [3333.3333333333335, 0, 639.5, 0, 3333.3333333333335, 511.5, 0, 0, 1]
distortion_model: plumb_bob
distortion_coefficients:
  rows: 1
  cols: 5
  data: [0, 0, 0, 0, 0]
table_extrinsics:
  rvec: [3.1415926535897931, 0, 0]
  tvec_mm: [-240.2658599806889, 180.95936352189904, 1000]
rms_reprojection_error_px: 0
