vehicle: fs_racecar
run: {maneuver: step_steer_left}
grid:
  body.mass: {start: 150.0, stop: 250.0, num: 1000000000000000000}
