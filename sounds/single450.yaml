# A 450 cc single-cylinder four-stroke (a motocross engine), the other Formula SAE choice the
# thesis names beside the four-cylinder (chapter 1: "single cylinder light-weight versus powerful
# four-cylinder engines"). Not the thesis car: a contrast preset, and a check that the synthesis
# follows the engine layout (one firing every two revolutions: firing order 0.5). Fields:
# sounds/README.md. Every level is estimated (no measurement behind it), as noted per line.
name: single 450 (contrast preset)
description: >-
  Single-cylinder four-stroke, one firing per two revolutions: a low, pulsing thump.

engine:
  cylinders: 1                # [-] single
  strokes: 4                  # [-] four-stroke

orders:                       # [-] levels estimated: a single radiates its firing order (0.5) and a
                              # dense row of its multiples; the crank order (1) is strong too
  - {order: 0.5, closed: 0.40, open: 1.00, phase: 0}    # firing order
  - {order: 1.0, closed: 0.25, open: 0.60, phase: 40}   # estimated
  - {order: 1.5, closed: 0.15, open: 0.45, phase: 80}   # estimated
  - {order: 2.0, closed: 0.10, open: 0.35, phase: 20}   # estimated
  - {order: 2.5, closed: 0.06, open: 0.25, phase: 60}   # estimated
  - {order: 3.0, closed: 0.04, open: 0.18, phase: 10}   # estimated
  - {order: 4.0, closed: 0.02, open: 0.10, phase: 30}   # estimated

intake:
  center: 400.0               # [Hz] estimated
  bandwidth: 500.0            # [Hz] estimated
  closed: 0.02                # [-] estimated
  open: 0.15                  # [-] estimated
  pulse_depth: 0.7            # [-] estimated
  pulse_sharpness: 2          # [-] estimated
  follows_cut: false          # air still flows during a cut

exhaust:
  center: 150.0               # [Hz] estimated
  bandwidth: 400.0            # [Hz] estimated
  closed: 0.05                # [-] estimated
  open: 0.35                  # [-] estimated
  pulse_depth: 0.95           # [-] estimated: one hard blow-down per cycle
  pulse_sharpness: 12         # [-] estimated: short pulse, ~1/8 of the cycle
  follows_cut: true

level:
  master: 0.30                # [-] estimated
  drive: 2.0                  # [-] estimated: a rougher, more saturated bark
  rpm_ref: 11000.0            # [rpm] estimated: usual rev limit of a 450 single
  rpm_exponent: 0.5           # [-] estimated
  stall_rpm: 400.0            # [rpm] estimated

limiter:
  cut_rate: 12.0              # [Hz] estimated
  cut_duty: 0.5               # [-] estimated
  cut_level: 0.10             # [-] estimated

shift:
  cut_level: 0.15             # [-] estimated
  clunk_level: 0.30           # [-] estimated
  clunk_decay: 15.0           # [ms] estimated
  clunk_center: 200.0         # [Hz] estimated

tire:                         # same slicks as gsxr600.yaml
  threshold: 0.7              # [-] estimated
  full: 1.3                   # [-] estimated
  center: 950.0               # [Hz] estimated
  bandwidth: 180.0            # [Hz] estimated
  level: 0.30                 # [-] estimated
  kappa_peak: 0.12            # [-] estimated
  alpha_peak: 0.14            # [rad] estimated

smoothing:
  fade: 2.0                   # [ms] estimated
