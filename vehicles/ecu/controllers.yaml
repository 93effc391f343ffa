# AWD ECU controller calibration (Gryphon Racing 2005 car; MSc thesis sections named per number).
# Loaded by dil_app.config.ecu_calibration.load_controller_calibration. Units in [brackets].
# "thesis" = the number is stated in the text; "estimated" = the thesis shows it only
# as a figure (or not at all) and the value here is our estimate of that figure.

ytc:                       # yaw target control, 3.7.1: K * yaw_error
  gain: 5000.0             # [MBengt/(rad/s)] thesis 3.7.1 ("calibrated to a value of 5000")

ydc:                       # yaw damping control, 3.7.2
  gain: 400.0              # [MBengt/(rad/s^2)] thesis 3.7.2 ("calibrated to a value of 400")
  mode: signed             # signed: K * sgn(ay) * yaw_acc (PD of yaw rate, 3.7.3; YawAccelPos, fig. C.2)
                           # abs:    K * |yaw_acc|         (the |YawAccelPos| port label, fig. C.2)

svc:                       # slip velocity control, 3.7.4: K * |slip angle velocity|
  gain: 2500.0             # [MBengt/(rad/s)] thesis 3.7.4 ("calibrated to a value of 2500")

locked:
  stiffness: 5000.0        # [MBengt] thesis 3.7 (saturation maximum, 0-5000 MBengt)

legacy_map:                # 2004 feed-forward map, 2.2.3 and fig. 2.5 (a plot without numbers)
  # Shape from 2.2.3: stiffness rises with longitudinal acceleration and falls as lateral
  # acceleration approaches its peak (~12.4-12.8 m/s^2, 5.1.3); all table values estimated.
  ax_breakpoints: [0.0, 2.0, 4.0, 6.0, 8.0]      # [m/s^2] |ax|, estimated (car's ~0.8 g peak)
  ay_breakpoints: [0.0, 4.0, 8.0, 11.0, 14.0]    # [m/s^2] |ay|, estimated (peak ~12.5, thesis 5.1.3)
  stiffness:                                     # [MBengt] rows: |ay| breakpoints; columns: |ax|; estimated
    - [0.0, 1000.0, 2500.0, 4000.0, 5000.0]      # |ay| =  0
    - [0.0,  800.0, 2000.0, 3500.0, 4500.0]      # |ay| =  4
    - [0.0,  500.0, 1500.0, 2500.0, 3500.0]      # |ay| =  8
    - [0.0,  200.0,  800.0, 1500.0, 2000.0]      # |ay| = 11
    - [0.0,    0.0,  300.0,  800.0, 1000.0]      # |ay| = 14
  full_throttle: 0.95      # [-] throttle fraction that counts as full, estimated ("full throttle locking function", 2.2.3)
  locked_stiffness: 5000.0 # [MBengt] thesis 3.7 (maximum stiffness)

fuzzy:                     # Mamdani controller, 6.7.3; sets from appendix C.4 (figs C.3-C.5)
  # The figures give the variables' ranges, the set names and "triangular or trapezoidal"
  # shapes (6.7.3); the breakpoints are estimated: evenly spaced cores, shoulders at the ends.
  yaw_error:               # [rad/s] sign-corrected yaw error (6.7.3: negated in left turns)
    range: [-3.0, 3.0]     # [rad/s] thesis fig. C.4 axis
    sets:                  # points [rad/s], estimated
      - {name: NB,   shape: trap, points: [-3.0, -3.0, -2.0, -1.0]}
      - {name: NS,   shape: tri,  points: [-2.0, -1.0, 0.0]}
      - {name: zero, shape: tri,  points: [-1.0, 0.0, 1.0]}
      - {name: PS,   shape: tri,  points: [0.0, 1.0, 2.0]}
      - {name: PB,   shape: trap, points: [1.0, 2.0, 3.0, 3.0]}
  slip_rate:               # [rad/s] |slip angle velocity|
    range: [0.0, 3.0]      # [rad/s] thesis fig. C.3 axis
    sets:                  # points [rad/s], estimated
      - {name: zero, shape: trap, points: [0.0, 0.0, 0.0, 1.0]}
      - {name: PS,   shape: tri,  points: [0.0, 1.0, 2.0]}
      - {name: PB,   shape: trap, points: [1.0, 2.0, 3.0, 3.0]}
  stiffness:               # [MBengt] output
    range: [-1000.0, 8000.0]  # [MBengt] thesis fig. C.5 axis
    sets:                  # points [MBengt], estimated; "off" centred on 0 so its centroid is 0 (6.7.3); quote "off" (YAML reads bare off as false)
      - {name: "off", shape: tri, points: [-1000.0, 0.0, 1000.0]}   # centroid 0
      - {name: low,  shape: tri, points: [0.0, 2000.0, 4000.0]}    # centroid 2000
      - {name: high, shape: tri, points: [2000.0, 5000.0, 8000.0]} # centroid 5000 (locked)
  grid_points: 901         # [-] defuzzification grid: 10 MBengt steps over the range (implementation choice)
  rules:                   # thesis table 6.1 (all 15 rules): IF yaw_error AND slip_rate THEN stiffness
    - {yaw_error: NB,   slip_rate: zero, stiffness: "off"}
    - {yaw_error: NB,   slip_rate: PS,   stiffness: "off"}
    - {yaw_error: NB,   slip_rate: PB,   stiffness: "off"}
    - {yaw_error: NS,   slip_rate: zero, stiffness: "off"}
    - {yaw_error: NS,   slip_rate: PS,   stiffness: "off"}
    - {yaw_error: NS,   slip_rate: PB,   stiffness: low}
    - {yaw_error: zero, slip_rate: zero, stiffness: "off"}
    - {yaw_error: zero, slip_rate: PS,   stiffness: low}
    - {yaw_error: zero, slip_rate: PB,   stiffness: high}
    - {yaw_error: PS,   slip_rate: zero, stiffness: low}
    - {yaw_error: PS,   slip_rate: PS,   stiffness: high}
    - {yaw_error: PS,   slip_rate: PB,   stiffness: high}
    - {yaw_error: PB,   slip_rate: zero, stiffness: high}
    - {yaw_error: PB,   slip_rate: PS,   stiffness: high}
    - {yaw_error: PB,   slip_rate: PB,   stiffness: high}

shaping:                   # output shaping, 3.7, and transport delay, fig. C.2
  period: 0.010            # [s] ECU loop, thesis 3.2.5
  rise_limit: 1.0e4        # [MBengt/loop] thesis 3.7
  fall_limit: 1.0e6        # [MBengt/loop] thesis 3.7
  min_stiffness: 0.0       # [MBengt] thesis 3.7
  max_stiffness: 5000.0    # [MBengt] thesis 3.7
  lag_coefficient: 0.99    # [-] thesis 3.7 ("first order lag filter with a coefficient 0.99")
  lag_weight: input        # input: f = 0.99 s + 0.01 f_prev (our reading); previous: f = 0.99 f_prev + 0.01 s
  delay: 0.025             # [s] thesis fig. C.2 ("25ms Transport Delay")
