# Logitech G29 Driving Force (USB 046d:c24f, PS mode switch; hid-logitech / hid-lg4ff).
# pygame indices: axis 0 wheel, 1 clutch, 2 throttle, 3 brake; pedals +1 released, -1
# floored (CARLA's wheel_config.ini for the G29 and its manual_control_steeringwheel.py).
# Buttons: 0 cross, 1 square, 2 circle, 3 triangle, 4 right paddle, 5 left paddle, 6 R2, 7 L2,
# 8 share, 9 options, 10 R3, 11 L3, 12-18 shifter gears, 19 plus, 20 minus, 23 enter, 24 PS
# (Logitech's G29 key codes, the same HID order under Linux). Hat 0: the d-pad.
name: Logitech G29
match: ["G29"]   # SDL: "Logitech G29 Driving Force Racing Wheel" (not the G920: another layout)
steering:
  axis: 0
  invert: true
  raw_min: -1.0
  raw_max: 1.0
  dead_zone: 0.0
  gamma: 1.0
  mode: one_to_one
  rotation_deg: 900.0   # [deg] lock to lock, Logitech G29 specification
throttle: {axis: 2, raw_min: -1.0, raw_max: 1.0, invert: true, dead_zone: 0.03, gamma: 1.0}
brake:    {axis: 3, raw_min: -1.0, raw_max: 1.0, invert: true, dead_zone: 0.03, gamma: 1.0}
clutch:   {axis: 1, raw_min: -1.0, raw_max: 1.0, invert: true, dead_zone: 0.05, gamma: 1.0}
buttons:
  shift_up: {button: 4}          # right paddle
  shift_down: {button: 5}        # left paddle
  controller_next: {button: 9}   # options
  reset: {button: 8}             # share
  pause: {button: 24}            # PS
ffb:
  max_torque: 2.2       # [N m] G29 peak (commonly quoted ~2.2 N m; estimated, not a Logitech figure)
  # [-] wheel torque per car steering-wheel torque: the shipped car's peak in a steady 12 m/s
  # corner is ~11.8 N m (python -m dil_app.adapters.ffb), so 0.17 puts it at ~90 % of the
  # wheel's peak and the lightening past the front tires' peak (to ~5 N m) is felt, not clipped
  gain: 0.17
  invert: false
  # [rad/s] wheel speed at which the firmware damper's full coefficient gives the peak torque:
  # estimated (one turn a second), not checked on hardware; plausible 3-20; 0 = damping in the constant force
  damper_speed: 6.3
