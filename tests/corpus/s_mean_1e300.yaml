vehicle: fs_racecar
run: {maneuver: step_steer_left}
parameters:
  body.mass: {normal: {mean: 1.0e+300, sd: 1.0}}
samples: 2
