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
  max_torque: 2.5       # [N m] G27 peak (commonly quoted ~2.5 N m; estimated, not a Logitech figure)
  # [-] wheel torque per car steering-wheel torque: the shipped car's peak in a steady 12 m/s
  # corner is ~11.8 N m (python -m dil_app.adapters.ffb), so 0.2 puts it at ~90 % of the
  # wheel's peak and the lightening past the front tires' peak (to ~5 N m) is felt, not clipped
  gain: 0.2
  invert: false
  # [rad/s] wheel speed at which the firmware damper's full coefficient gives the peak torque:
  # estimated (one turn a second), not checked on hardware; plausible 3-20; 0 = damping in the constant force
  damper_speed: 6.3
