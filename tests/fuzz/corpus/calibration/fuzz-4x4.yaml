name: "fuzz-4x4"
depth: {fx: 3.6, fy: 3.6, cx: 1.5, cy: 1.5, width: 4, height: 4}
rgb: {fx: 3.2, fy: 3.2, cx: 1.5, cy: 1.5, width: 4, height: 4}
R_CD: [1, 0, 0, 0, 1, 0, 0, 0, 1]
t_CD: [0.025, 0, 0]
disparity: {a: 351.3, b: 1092.5, min_raw: 0, max_raw: 2046, min_z: 0.3, max_z: 10.0}
