vehicle: fs_racecar
run: {maneuver: step_steer_left}
parameters:
  body.mass: {normal: {mean: 207.0, sd: 1.0}}
samples: 2
