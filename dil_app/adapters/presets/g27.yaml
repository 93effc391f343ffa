# Logitech G27 Racing Wheel (USB 046d:c29b, hid-lg4ff native mode). pygame indices: axis 0
# wheel, 1 throttle, 2 brake, 3 clutch (public pygame G27 wheel configurations); pedals +1
# released, -1 floored (CARLA's Logitech assumption). Buttons: 4 right paddle, 5 left paddle
# (Boxer's G25/G27 profile, HID usage order; estimated for the G27), 6-7 wheel buttons
# (estimated). Hat 0: the shifter's d-pad.
name: Logitech G27
match: ["G27"]
steering:
  axis: 0
  invert: true
  raw_min: -1.0
  raw_max: 1.0
  dead_zone: 0.0
  gamma: 1.0
  mode: one_to_one
  rotation_deg: 900.0   # [deg] lock to lock, Logitech G27 specification
throttle: {axis: 1, raw_min: -1.0, raw_max: 1.0, invert: true, dead_zone: 0.03, gamma: 1.0}
brake:    {axis: 2, raw_min: -1.0, raw_max: 1.0, invert: true, dead_zone: 0.03, gamma: 1.0}
clutch:   {axis: 3, raw_min: -1.0, raw_max: 1.0, invert: true, dead_zone: 0.05, gamma: 1.0}
buttons:
  shift_up: {button: 4}
  shift_down: {button: 5}
  controller_next: {button: 6}
  reset: {button: 0}
  pause: {button: 7}
ffb:
  max_torque: 2.5       # [N m] G27 peak (public spec tables, ~2.5 N m)
  invert: false
