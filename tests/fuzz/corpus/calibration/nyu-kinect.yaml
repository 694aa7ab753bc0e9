# The NYU Depth v2 Kinect v1 calibration (docs/FORMATS.md, "Calibration"); the default.
# Frames: D depth (IR) camera, C RGB camera, x right, y down, z forward; p_C = R_CD * p_D + t_CD.
name: "nyu-kinect"
depth:
  fx: 582.6245
  fy: 582.6910
  cx: 313.0448
  cy: 238.4439
  width: 640
  height: 480
rgb:
  fx: 518.8579
  fy: 519.4696
  cx: 325.5824
  cy: 253.7362
  width: 640
  height: 480
R_CD: [1, 0, 0, 0, 1, 0, 0, 0, 1]
t_CD: [0.025032, -0.000293, 0.000662]
# Raw 11-bit disparity to metres: z = a / (b - raw); valid when min_raw <= raw <= max_raw,
# raw != 2047 and min_z <= z <= max_z. (NYU's projection code also drops raw < 600, i.e. z < 0.71 m;
# set min_raw: 600 to match it.)
disparity:
  a: 351.3
  b: 1092.5
  min_raw: 0
  max_raw: 2046
  min_z: 0.3
  max_z: 10.0
