# A generic XInput-style gamepad (Xbox 360/One pad on Linux's xpad driver, and most pads SDL
# sees the same way): axis 0 left stick x, 1 left stick y, 2 left trigger, 3 right stick x,
# 4 right stick y, 5 right trigger; triggers -1 released, +1 pulled. Buttons 0 A, 1 B, 2 X,
# 3 Y, 4 LB, 5 RB, 6 Back, 7 Start, 8 Guide; hat 0 the d-pad (SDL's gamecontrollerdb entry
# for the X360 controller: a:b0 b:b1 x:b2 y:b3 leftshoulder:b4 rightshoulder:b5 back:b6
# start:b7 leftx:a0 lefttrigger:a2 righttrigger:a5 dpup:h0.1). No clutch: the driver
# launches with the automatic clutch. Also the fallback for an unknown joystick.
name: Generic gamepad
match: ["gamepad", "X-Box", "Xbox", "XInput", "Controller"]
steering:
  axis: 0
  invert: true          # stick left is negative
  raw_min: -1.0
  raw_max: 1.0
  dead_zone: 0.08       # [-] thumb sticks rest off centre by a few percent (estimated)
  gamma: 1.6            # [-] finer near the centre: a stick has ~25 mm of travel (estimated)
  mode: scaled          # the stick's travel spans the car's +-100 deg
  rotation_deg: 200.0   # [deg] nominal: with mode scaled only the ends matter
throttle: {axis: 5, raw_min: -1.0, raw_max: 1.0, dead_zone: 0.04, gamma: 1.0}
brake:    {axis: 2, raw_min: -1.0, raw_max: 1.0, dead_zone: 0.04, gamma: 1.0}
buttons:
  shift_up: {button: 5}          # RB
  shift_down: {button: 4}        # LB
  controller_next: {button: 3}   # Y
  reset: {button: 6}             # Back
  pause: {button: 7}             # Start
