vehicle: fs_racecar
run: {maneuver: step_steer_left}
grid:
  body.mass: {start: 1.0, stop: 2.0, num: 1000}
  driver.mass: {start: 50.0, stop: 100.0, num: 1000}
  aero.drag_area: {start: 0.0, stop: 1.0, num: 1000}
