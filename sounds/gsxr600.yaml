# Engine sound of the thesis car: the 2001 Suzuki GSX-R600 inline four, four-stroke, 600 cc,
# with the 20 mm Formula SAE intake restrictor (thesis 4.2.1). Fields: sounds/README.md.
# The thesis itself (4.3.1, listing C.1) played a 25 % duty rectangle wave at
# 0.33 x nEngine [rad/s] (= 2.1 pulses per revolution, the firing frequency) with an
# amplitude 16000 (1 + Gas) through the Tcl "snack" library; this preset keeps that firing
# frequency and that "louder with throttle" and adds what a real engine also makes.
name: GSX-R600 (restricted, FSAE)
description: >-
  2001 GSX-R600 inline four, 180 deg flat-plane crank, even firing every 180 deg of crank,
  4-2-1 exhaust, 20 mm intake restrictor.

engine:
  cylinders: 4                # [-] thesis 4.2.1 ("600 cc ... four-cylinder")
  strokes: 4                  # [-] thesis 4.2.1 (double-overhead-cam four-stroke)

# Engine orders [multiples of crank rotation frequency] with their level at closed and at
# full throttle [-, relative]. Firing order 2 (2 pulses per revolution) and its multiples
# dominate an even-firing inline four; the half orders (0.5, 1.5, 2.5: once per 2-rev cycle)
# and the crank order come from cylinder-to-cylinder differences and the 4-2-1 collector.
# Levels estimated: typical order analyses of I4 exhaust noise put the half orders and the
# crank order 15-25 dB under the firing order, the 4th order 6-10 dB under it, and the
# load raises the higher orders more than the firing order (sharper pressure pulses).
orders:
  - {order: 0.5, closed: 0.04, open: 0.08, phase: 0}    # estimated: cycle order, cylinder imbalance
  - {order: 1.0, closed: 0.06, open: 0.10, phase: 30}   # estimated: crank order, rotating imbalance
  - {order: 1.5, closed: 0.03, open: 0.06, phase: 60}   # estimated: half order, 4-2-1 pairing
  - {order: 2.0, closed: 0.40, open: 1.00, phase: 0}    # firing order (thesis C.1: 0.33 nEngine)
  - {order: 2.5, closed: 0.02, open: 0.05, phase: 90}   # estimated: half order
  - {order: 3.0, closed: 0.03, open: 0.07, phase: 45}   # estimated
  - {order: 4.0, closed: 0.14, open: 0.42, phase: 20}   # estimated: 2nd firing harmonic
  - {order: 6.0, closed: 0.06, open: 0.22, phase: 70}   # estimated: 3rd firing harmonic
  - {order: 8.0, closed: 0.03, open: 0.13, phase: 10}   # estimated: 4th firing harmonic
  - {order: 10.0, closed: 0.01, open: 0.07, phase: 50}  # estimated: 5th firing harmonic

intake:                       # induction roar through the 20 mm restrictor
  center: 650.0               # [Hz] estimated: restrictor-plenum Helmholtz band of ~2-3 L plenums
  bandwidth: 700.0            # [Hz] estimated: broad, turbulent flow noise
  closed: 0.02                # [-] estimated: throttle shut, little flow
  open: 0.22                  # [-] estimated: choked restrictor roars at full throttle
  pulse_depth: 0.6            # [-] estimated: each intake stroke pulls a pulse of air
  pulse_sharpness: 2          # [-] estimated: soft pulses (plenum smooths them)
  follows_cut: false          # air still flows during an ignition cut

exhaust:                      # exhaust blow-down noise between the firing tones
  center: 220.0               # [Hz] estimated: 4-2-1 header / silencer band
  bandwidth: 500.0            # [Hz] estimated
  closed: 0.04                # [-] estimated
  open: 0.30                  # [-] estimated: grows with load (hotter, harder blow-down)
  pulse_depth: 0.85           # [-] estimated: blow-down is strongly pulsed at the firing frequency
  pulse_sharpness: 6          # [-] estimated: sharp pulses (short blow-down, ~1/4 of a firing period)
  follows_cut: true           # no combustion, no blow-down

level:
  master: 0.30                # [-] estimated: leaves headroom for the soft clipper at full load
  drive: 1.6                  # [-] estimated: mild saturation adds the rasp of a loud engine
  rpm_ref: 13500.0            # [rpm] the rev limit of vehicles/fs_racecar.yaml
  rpm_exponent: 0.6           # [-] estimated: ~15 dB more from idle (3800 rpm) to the limiter at full load
  stall_rpm: 400.0            # [rpm] estimated: below this the engine is not running

limiter:                      # vehicles/fs_racecar.yaml engine.rev_limit cuts the fuel above 13500 rpm
  cut_rate: 18.0              # [Hz] estimated: the "brap" of a sportbike hard-cut limiter, 15-25 Hz
  cut_duty: 0.45              # [-] estimated
  cut_level: 0.12             # [-] estimated: mechanical noise and unburnt-mixture flow remain

shift:                        # ignition-cut flat shift, gearbox.shift_time 0.08 s (vehicles/fs_racecar.yaml)
  cut_level: 0.18             # [-] estimated: the model cuts the fuel completely during a shift
  clunk_level: 0.25           # [-] estimated: dog-ring engagement of a sequential box
  clunk_decay: 12.0           # [ms] estimated
  clunk_center: 240.0         # [Hz] estimated: gearbox-case resonance

tire:                         # squeal of the slicks when they slide
  threshold: 0.7              # [-] estimated: audible a little before the force peak
  full: 1.3                   # [-] estimated: fully sliding
  center: 950.0               # [Hz] estimated: tread stick-slip band of racing slicks, 0.6-1.5 kHz
  bandwidth: 180.0            # [Hz] estimated: a narrow, tonal squeal
  level: 0.30                 # [-] estimated
  kappa_peak: 0.12            # [-] estimated: peak longitudinal force of FSAE slicks at 10-15 % slip
  alpha_peak: 0.14            # [rad] estimated: peak lateral force near 8 deg slip angle

smoothing:
  fade: 2.0                   # [ms] estimated: ramps every cut over 2 ms, short enough to sound hard
