# The guessed parameters the chapter-5 claims may depend on, each with the plausible range it
# may take and why: `dil validate --tornado` reruns the claims' scorecard with each one at the
# low and at the high end of its range (one at a time, everything else as shipped).
# Values the thesis gives are not here: they stay as given. `shipped` must equal the shipped
# file's value (tests/test_claims.py checks it); numeric ranges must contain it.
# path: a vehicle-file path; `ecu.` paths change vehicles/ecu/controllers.yaml; `driver.` the
# maneuver driver (dil_app/driver/maneuver_driver.py DRIVER_DEFAULTS). `vehicles:` limits a
# guess to those vehicle files (default: all three).
guesses:
  - path: tires.scaling.LMUY
    low: 0.60
    high: 0.80
    shipped: 0.75
    why: >-
      belt-to-road friction scaling of our .tir (TTC belt friction reads above asphalt; 2/3 is
      the usual rule, 0.6-0.8 the spread); the thesis car's 12.4-12.8 m/s^2 (5.1.3) sits low in it
  - path: tires.scaling.LMUX
    low: 0.60
    high: 0.80
    shipped: 0.75
    why: as LMUY, longitudinal
  - path: tires.scaling.LKY
    low: 0.70
    high: 1.30
    shipped: 1.0
    why: cornering stiffness of our .tir is chosen, not fitted (+-30 % spans FSAE slicks of this size)
  - path: tires.scaling.LKX
    low: 0.70
    high: 1.30
    shipped: 1.0
    why: slip stiffness chosen, not fitted (+-30 %)
  - path: differentials.bias_ratio_rear
    low: 1.5
    high: 4.0
    shipped: 2.5
    why: cam-and-pawl LSD bias, the thesis used CarMaker's unstated default (4.2.2); 1.5-4 spans such units
  - path: differentials.bias_ratio_front
    low: 1.5
    high: 4.0
    shipped: 2.5
    why: as the rear
  - path: coupling.hydraulic_lag
    vehicles: [fs_racecar]
    low: 0.02
    high: 0.15
    shipped: 0.06
    why: pressure build-up of the Haldex pump, not given (electro-hydraulic couplings respond in 20-150 ms)
  - path: coupling.piston_area
    vehicles: [fs_racecar]
    low: 1.5e-3
    high: 4.0e-3
    shipped: 2.5e-3
    why: >-
      slave piston area of eq. 3.2 (44-71 mm bore); stands for the whole unstated product
      mu_c R_c A_s, i.e. the torque a given stiffness command passes
  - path: coupling.pressure_law
    vehicles: [fs_racecar]
    low: square
    high: linear
    shipped: square
    why: >-
      reading of eq. 3.1: Pc = Cc dn^2 / Kc (the "2" above it in the text) or Pc = Cc dn / Kc
      (torque / speed difference = "stiffness", as 3.4 defines the word)
  - path: coupling.curve
    vehicles: [fs_racecar_passive]
    low: [[0.0, 0.0], [15.0, 75.0], [30.0, 125.0]]
    high: [[0.0, 0.0], [3.989, 75.0], [7.979, 125.0]]
    shipped: [[0.0, 0.0], [15.0, 75.0], [30.0, 125.0]]
    why: >-
      reading of 3.8.1's "75 Nm at 15 rad/s and 125 Nm at 30 rad/s": across the coupling
      (shipped) or between the axles (high: the same curve at 1/3.76 of the speed difference)
  - path: ecu.shaping.lag_weight
    vehicles: [fs_racecar]
    low: input
    high: previous
    shipped: input
    why: reading of 3.7's "first order lag filter with a coefficient 0.99" (weight of the new sample, or of the old)
  - path: ecu.ydc.mode
    vehicles: [fs_racecar]
    low: signed
    high: abs
    shipped: signed
    why: reading of 3.7.2 and fig. C.2 (sgn(ay) yaw acceleration, or its absolute value)
  - path: driver.grip_fraction
    low: 0.0
    high: 1.0
    shipped: 0.0
    why: >-
      whether "accelerate using IPG driver" keeps to a friction circle of the car's grip
      (4.3.0.1: the driver knew the car's maximum traction and lateral acceleration); 0 = no circle
  - path: driver.accel_max
    low: 3.5
    high: 4.5
    shipped: 4.0
    why: >-
      how hard "accelerate using IPG driver" accelerates [m/s^2]: figures 5.9-5.10 put the step
      steer's step at v = ay / r = 12.4-16 m/s, 3.5 s after a standing start (3.5-4.6 m/s^2);
      full demand (the earlier reading, --set driver.accel_max=inf) puts it at 85 km/h
  - path: ecu.estimators.yaw_error
    vehicles: [fs_racecar]
    low: target - measured
    high: measured - target
    shipped: target - measured
    why: >-
      reading of fig. 3.9's yaw error (3.6.5): target - measured, the figure's order, so YTC
      stiffens the centre while the car yaws less than the neutral reference; or measured - target,
      stiffening only when the car yaws more (oversteers)
