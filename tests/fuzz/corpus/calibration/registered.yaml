name: tum-default
depth:
  fx: 525
  fy: 525
  cx: 319.5
  cy: 239.5
rgb:
  fx: 525
  fy: 525
  cx: 319.5
  cy: 239.5
t_CD: [0, 0, 0]
