# Sensor calibration of the Gryphon Racing 2005 AWD ECU (thesis chapter 3), read by
# dil_app.config.ecu_calibration.load_sensor_params / load_estimator_calibration.
# Every number states its unit and its source: a thesis section, or "estimated: why".
# Angles of the steering channel are steering-wheel degrees, ISO 8855 signs (left positive).

imu:                        # Bosch 0247800622 on the 500 kbit/s CAN bus (3.2.5)
  period: 0.010             # [s] 3.2.5: "at a rate of 10ms per sample"
  # Resolution and range: those of the IMU frames in vehicles/can/dil_awd.dbc (Bosch MM5-style
  # layout: 0.0001274 g and 0.005 deg/s per bit, +-4.17 g, +-163.8 deg/s), so the CAN encoder
  # re-rounds by at most float noise. estimated: 3.2.5 does not give the 0247800622's figures.
  accel_resolution: 0.0012494  # [m/s^2] 0.0001274 g x 9.80665
  yaw_rate_resolution: 8.7266e-5  # [rad/s] 0.005 deg/s
  accel_range: 40.915       # [m/s^2] 4.1722 g, the DBC signal's limit
  yaw_rate_range: 2.8595    # [rad/s] 163.835 deg/s, the DBC signal's limit
  noise_ax: 0.02            # [m/s^2] estimated: 1-sigma output noise after the internal filter
  noise_ay: 0.02            # [m/s^2] estimated, as ax
  noise_yaw_rate: 0.002     # [rad/s] estimated: ~0.1 deg/s 1-sigma
  bias_ax: 0.0              # [m/s^2] estimated: calibrated out at the start (set for fault studies)
  bias_ay: 0.0              # [m/s^2]
  bias_yaw_rate: 0.0        # [rad/s]

wheel_speed:                # Honeywell GT101 hall sensors, TPU period measurement (3.3.1)
  teeth: 32                 # [-] 3.3.1: 32-tooth wheel on the outer CV joint (turns with the wheel)
  timeout: 0.100            # [s] estimated: no edge for 100 ms reads 0 (below 1.96 rad/s, ~0.5 m/s)
  timer_resolution: 1.0e-6  # [s] estimated: TPU time base (TCR1) tick used to time-stamp edges

engine_speed:               # VR pickup + LM1815, TPU Programmable Time Accumulator (3.3.2)
  teeth: 8                  # [-] 3.3.2: 8-tooth wheel, taken to turn at crank speed
  timeout: 0.100            # [s] estimated: as the wheel speeds (reads 0 below 7.9 rad/s, 75 rpm)
  timer_resolution: 1.0e-6  # [s] estimated, as the wheel speeds

gps:                        # simulated GPS ground speed (3.6.1)
  period: 0.200             # [s] 3.6.1: "simulated 5 Hz GPS velocity data"
  phase: 0.0                # [s] estimated: first fix at ECU time 0 (then every period)
  resolution: 0.01          # [m/s] estimated: speed output resolution of a receiver of the period
  noise: 0.05               # [m/s] estimated: 1-sigma Doppler speed accuracy of a 5 Hz receiver

adc:                        # MPC555 QADC (3.2)
  bits: 10                  # [-] 3.2: 10-bit conversion
  reference: 5.0            # [V] 3.2: 5 V reference

# Analog channels: value_lo..value_hi [unit] map linearly onto volts_lo..volts_hi; a conversion
# outside valid_lo..valid_hi [V] flags the channel in Readings.adc_fault. cut_bias is the rail the
# weak bias resistor pulls a severed line to (3.2): ground (0 V) or reference (5 V).
steering:                   # linear potentiometer on the rack (3.2.1); rack travel is linear in
  unit: deg                 # steering-wheel angle (rack_ratio, 4.2.7), so it is calibrated in deg
  value_lo: -100.0          # [deg] 3.2.1: 200 deg of steering-wheel travel, +-100 (full right)
  value_hi: 100.0           # [deg] (full left)
  volts_lo: 0.5             # [V] estimated: 0.5-4.5 V over the rack travel so that a cut or
  volts_hi: 4.5             # [V]  shorted line (0 or 5 V) lies outside the working range
  valid_lo: 0.25            # [V] estimated: half-way between the rail and the end of travel
  valid_hi: 4.75            # [V]
  noise: 0.002              # [V] estimated: ~0.4 LSB of input noise after the RC filter (3.2)
  cut_bias: ground          # estimated: tied to ground, reads 0 V = outside the valid band (detected)

brake_front:                # MSP300-1000-P-4-A-1 transducer near the front master cylinder (3.2.2)
  unit: psi
  value_lo: 0.0             # [psi] 3.2.2
  value_hi: 1000.0          # [psi] 3.2.2: 0-5 V linearly proportional to 0-1000 psi
  volts_lo: 0.0             # [V] 3.2.2
  volts_hi: 5.0             # [V] 3.2.2
  valid_lo: 0.0             # [V] the transducer uses the whole range: a line cut to ground is not detectable
  valid_hi: 4.9             # [V] estimated: 980 psi, beyond the 711 psi design maximum (3.2.2): a line
                            #     shorted to the reference is (as vehicles/ecu/faults.yaml)
  noise: 0.002              # [V] estimated, as steering
  cut_bias: ground          # estimated: a cut line reads 0 psi (no brake torque estimated: benign)

brake_rear:                 # as brake_front, rear circuit (3.2.2)
  unit: psi
  value_lo: 0.0
  value_hi: 1000.0
  volts_lo: 0.0
  volts_hi: 5.0
  valid_lo: 0.0
  valid_hi: 4.9
  noise: 0.002
  cut_bias: ground

throttle:                   # potentiometer on the throttle shaft, idle stop 0 %, full 100 % (3.2.3)
  unit: "%"
  value_lo: 0.0             # [%] 3.2.3
  value_hi: 100.0           # [%] 3.2.3
  volts_lo: 0.5             # [V] estimated: the pot's travel between its end stops
  volts_hi: 4.5             # [V] estimated
  valid_lo: 0.25            # [V] estimated
  valid_hi: 4.75            # [V] estimated
  noise: 0.002              # [V] estimated
  cut_bias: ground          # estimated: a cut line reads 0 V -> 0 % (closed throttle) and is flagged

gear:                       # GSX-R600 gear-position switch, resistor ladder from 5 V (3.2.4)
  # [V] nominal output in N, 1st .. 6th. estimated: typical GSX-R gear-position sensor readings;
  # the bands are half-way between neighbours, outer limits valid_lo / valid_hi.
  volts: [0.60, 1.36, 1.77, 2.49, 3.23, 4.10, 4.55]
  valid_lo: 0.20            # [V] estimated: below this the line is shorted to ground
  valid_hi: 4.80            # [V] estimated: above this the switch is open / the line is cut
  noise: 0.04               # [V] estimated: 3.2.4 "tended to be noisy" (5 sigma inside the 1-2 band)
  drift: 0.0                # [V] estimated: temperature drift of the ladder (3.2.4), set for studies
  filter_tau: 0.010         # [s] estimated: first-order low-pass on the sampled voltage (3.2.4)
  debounce_ticks: 4         # [-] estimated: a new band must hold 4 ticks (40 ms) to be accepted;
                            # a shift is accepted <= 60 ms after the drum moves (filter + debounce)
  neutral_hold: 0.09        # [s] estimated: the model passes through neutral for gearbox.shift_time
                            # (0.08 s) in every shift; the drum does not, so the sensor keeps the
                            # old gear's voltage for up to this long before showing neutral
  cut_bias: reference       # the ladder's pull-up: a cut sensor line reads 5 V (no valid band)

estimators:                 # dil_app.ecu.estimators (3.6)
  yaw_delay: 0.048          # [s] 3.6.5, eq. 3.3: transport lag of the yaw-rate reference
  ay_deadband: 0.3          # [m/s^2] estimated: |ay| below this keeps the last sign of the yaw error
  yaw_acc_tau: 0.02         # [s] estimated: first-order filter on the differenced IMU yaw rate
  slip_estimator: oracle    # net | oracle (3.6.6); oracle reads the simulator's truth
  yaw_error: target - measured  # reading of fig. 3.9 (thesis order: r_ref - r, times sgn(ay));
                            # "measured - target" is the other reading, for dil validate --set
