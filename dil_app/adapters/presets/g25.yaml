# Logitech G25 Racing Wheel in native mode (USB 046d:c299, hid-lg4ff; the wheel starts in
# compatibility mode 046d:c294 with combined pedals and 200 deg, and the kernel >= 3.2 or
# ltwheelconf switches it). Axis order = SDL's order of the evdev ABS codes present:
# ABS_X wheel, ABS_Y throttle, ABS_Z brake, ABS_RZ clutch (estimated: same report layout
# as the G27, whose pygame indices 0 wheel / 1 throttle / 2 brake / 3 clutch are in public
# pygame wheel configurations). Pedals read +1 released and -1 floored (the HID value is 255
# at rest), as CARLA's manual_control_steeringwheel.py assumes for Logitech wheels.
# Buttons: 0-3 the shifter's four black buttons, 4 right paddle, 5 left paddle, 6-7 the two
# wheel buttons (HID usage order, Boxer's G25/G27 controller profile); 8-11 the shifter's
# red buttons (estimated). Hat 0: the shifter's d-pad.
# In compatibility mode (combined pedals) use instead, on axis 1:
#   throttle: {axis: 1, raw_min: -1.0, raw_max: 0.0, invert: true}
#   brake:    {axis: 1, raw_min: 0.0,  raw_max: 1.0}
name: Logitech G25
match: ["G25"]
steering:
  axis: 0
  invert: true          # SDL reports left as negative; ISO wants left +
  raw_min: -1.0
  raw_max: 1.0
  dead_zone: 0.0        # [-] a direct-drive-like belt wheel needs none
  gamma: 1.0
  mode: one_to_one
  rotation_deg: 900.0   # [deg] lock to lock, Logitech G25 specification
throttle: {axis: 1, raw_min: -1.0, raw_max: 1.0, invert: true, dead_zone: 0.03, gamma: 1.0}
brake:    {axis: 2, raw_min: -1.0, raw_max: 1.0, invert: true, dead_zone: 0.03, gamma: 1.0}
clutch:   {axis: 3, raw_min: -1.0, raw_max: 1.0, invert: true, dead_zone: 0.05, gamma: 1.0}
buttons:
  shift_up: {button: 4}          # right paddle
  shift_down: {button: 5}        # left paddle
  controller_next: {button: 6}   # wheel button (top right, estimated)
  reset: {button: 0}             # shifter black button (estimated)
  pause: {button: 7}             # wheel button (top left, estimated)
ffb:
  max_torque: 2.5       # [N m] peak of the G25's dual motors (commonly quoted ~2.5 N m; estimated, not a Logitech figure)
  # [-] wheel torque per car steering-wheel torque: the shipped car's peak in a steady 12 m/s
  # corner is ~11.8 N m (python -m dil_app.adapters.ffb), so 0.2 puts it at ~90 % of the
  # wheel's peak and the lightening past the front tires' peak (to ~5 N m) is felt, not clipped
  gain: 0.2
  invert: false
  # [rad/s] wheel speed at which the firmware damper's full coefficient gives the peak torque:
  # estimated (one turn a second), not checked on hardware; plausible 3-20; 0 = damping in the constant force
  damper_speed: 6.3
