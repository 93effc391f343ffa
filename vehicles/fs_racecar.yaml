# FS RaceCar: Gryphon Racing 2005 FSAE car, AWD with the Haldex limited-slip coupling.
# The thesis's main vehicle file (4.2, "FS RaceCar"). Positions are in the datum frame
# Fr1 of 4.2.5: on the ground, 0.5 m behind the rear axle, ISO 8855 axes (x fwd, y left, z up).
# Every number: [unit] source. "estimated" says why.
name: FS RaceCar (AWD, Haldex)
description: Gryphon Racing 2005 FSAE car with the Haldex LSC centre coupling (thesis 3.4, 4.2)

body:                       # sprung mass without the driver, table 4.5
  mass: 207.0               # [kg] table 4.5
  # [m] x, y: placed so that the whole car (sprung + wheels + carriers, 258 kg) reproduces the
  # measured split of table 4.4 (44.5 % front, 49.1 % left). The thesis's eq. 4.1-4.2 gave
  # x = 1.230, y = -0.011 by neglecting the 51 kg of wheels and carriers; with them included,
  # sprung front share = (0.445*258 - 27.2)/207 = 0.4232 -> x = 0.5 + 0.4232*1.64 = 1.1941 m,
  # sprung left share = (0.491*258 - 25.5)/207 = 0.4888 -> y = 1.2*(0.4888 - 0.5) = -0.0135 m.
  # z = 0.250 m table 4.5.
  cg: [1.1941, -0.0135, 0.250]
  inertia: [29.3, 94.0, 110.7]    # [kg m^2] Ixx, Iyy, Izz table 4.5

driver:                     # trim load, table 4.5
  mass: 90.0                # [kg] table 4.5
  cg: [1.478, 0.0, 0.364]   # [m] table 4.5
  inertia: [3.738, 9.152, 8.065]  # [kg m^2] table 4.5

geometry:
  wheelbase: 1.64           # [m] 4.2.5
  track_front: 1.2          # [m] 4.2.5 (average track; table 4.5's wheel y = 0.625 is not used)
  track_rear: 1.2           # [m] 4.2.5
  rear_axle_x: 0.5          # [m] Fr1 is 0.5 m behind the rear axle, 4.2.5

front_corner:
  wheel_mass: 11.9                      # [kg] table 4.5
  wheel_inertia: [0.229, 0.390, 0.229]  # [kg m^2] table 4.5
  spin_inertia: 0.433                   # [kg m^2] table 4.3 "Front Wheel" (with hub, rotor, CV joint)
  carrier_mass: 1.7                     # [kg] table 4.5
  carrier_inertia: [0.009, 0.012, 0.005]  # [kg m^2] table 4.5
rear_corner:
  wheel_mass: 10.8                      # [kg] table 4.5
  wheel_inertia: [0.226, 0.378, 0.226]  # [kg m^2] table 4.5
  spin_inertia: 0.415                   # [kg m^2] table 4.3 "Rear Wheel"
  carrier_mass: 1.1                     # [kg] table 4.5
  carrier_inertia: [0.007, 0.008, 0.002]  # [kg m^2] table 4.5

suspension:                 # linear kinematics, wheel travel along body z (4.2.6)
  front:
    wheel_rate: 20700.0     # [N/m] 4.2.6 (Kw = IR^2 Ks)
    damper_bump: 1150.0     # [N s/m] 4.2.6, as wheel rate
    damper_rebound: 1400.0  # [N s/m] 4.2.6
    static_camber: -1.0     # [deg] 4.2.6 (1.75e-2 rad)
    static_toe: 0.1167      # [deg] toe-in 7 arc-minutes, 4.2.6
    bump_travel: 0.025      # [m] estimated: 1 in of bump, FSAE rule-of-thumb minimum
    rebound_travel: 0.025   # [m] estimated, as bump
    bump_stop_rate: 200000.0  # [N/m] estimated: stiff elastomer stop, ~10x the wheel rate
  rear:
    wheel_rate: 27600.0     # [N/m] 4.2.6
    damper_bump: 1530.0     # [N s/m] 4.2.6
    damper_rebound: 1870.0  # [N s/m] 4.2.6
    static_camber: -1.0     # [deg] 4.2.6
    static_toe: 0.1167      # [deg] 4.2.6
    bump_travel: 0.025      # [m] estimated, as front
    rebound_travel: 0.025   # [m] estimated
    bump_stop_rate: 200000.0  # [N/m] estimated

tires:
  file: tires/fsae_20x7-13.tir   # our PAC2002 fit of a 20x7.0-13 FSAE tire (4.2.4); see tires/README.md
  vertical_damping: 50.0    # [N s/m] estimated: a slick's carcass damping is small next to the dampers

engine:                     # restricted 2001 GSX-R600, 20 mm restrictor (4.2.1, figure 4.2)
  # [rpm, N m] full-throttle torque at the crank incl. friction and drivetrain losses (figure 4.2).
  # Peak 55.0 N m: times the 1st-gear equivalent ratio 5.364 gives the 295 N m at the gearbox
  # output that 3.4 states. Shape: estimated from figure 4.2 (power peaks ~56 kW near 11000 rpm).
  full_throttle: [[0, 15.0], [1000, 20.0], [2000, 27.0], [3000, 33.0], [4000, 39.0],
                  [5000, 44.5], [6000, 49.0], [7000, 52.5], [8000, 54.5], [8500, 55.0],
                  [9000, 54.6], [10000, 52.5], [11000, 48.8], [12000, 44.0], [13000, 38.0],
                  [14000, 31.0], [15000, 22.0]]
  # [rpm, N m] zero-throttle torque (figure 4.2): friction proportional to speed plus closed-
  # throttle pumping losses growing exponentially, with the artificial idle-control bump to
  # positive values at 3000 rpm (4.2.1). Estimated to match figure 4.2 (about -40 N m at 15000 rpm).
  zero_throttle: [[0, 3.0], [1000, 5.0], [2000, 7.5], [3000, 9.0], [3500, 4.0], [4000, -1.5],
                  [5000, -4.5], [6000, -6.5], [8000, -10.0], [10000, -14.5], [12000, -21.0],
                  [13000, -25.5], [14000, -31.5], [15000, -40.0]]
  rev_limit: 13500.0        # [rpm] estimated: usual limiter of a restricted FSAE GSX-R600
  idle_speed: 3800.0        # [rpm] estimated: where the zero-throttle curve crosses zero
  inertia: 9.62e-3          # [kg m^2] table 4.3 "Engine"

clutch:
  max_torque: 130.0         # [N m] estimated: ~2.4x peak engine torque, at engine speed (the
                            # equivalent gear ratios of table 4.2 fold in the 1.926 primary drive)
  inertia_in: 5.28e-3       # [kg m^2] table 4.3 "Clutch In"
  inertia_out: 6.80e-3      # [kg m^2] table 4.3 "Clutch Out". Clutch and gearbox-in inertias turn at
                            # engine speed in the model, as table B.1 note 3 ("equivalent inertia at
                            # engine speed") and the equivalent ratios of table 4.2 imply. With the
                            # engine they add ~200 kg of equivalent mass in 1st gear.

gearbox:
  ratios: [5.364, 3.852, 3.082, 2.625, 2.327, 2.092]  # [-] equivalent ratios, table 4.2
  inertia_in: 8.50e-3       # [kg m^2] table 4.3 "Gearbox In"
  inertia_out: 3.12e-3      # [kg m^2] table 4.3 "Gearbox Out"
  shift_time: 0.08          # [s] estimated: ignition-cut flat shift of a sequential box

final_drive:
  # [-] estimated: 6th gear at the 13500 rpm limiter gives 160 km/h (3.3.1) with a 0.2475 m
  # rolling radius: 1413.7 rad/s / (44.44 m/s / 0.2475 m) / 2.092 = 3.76. Front = rear so the
  # coupling sees no speed difference in a straight line.
  ratio_front: 3.76
  ratio_rear: 3.76
  inertia_in: 6.23e-4       # [kg m^2] table 4.3 "Final-Drive In" (both axles: same ATV units, 4.2.2)
  inertia_out: 1.79e-2      # [kg m^2] table 4.3 "Final-Drive Out"

differentials:              # cam-and-pawl (AP/Suretrac) LSDs, 4.2.2
  bias_ratio_front: 2.5     # [-] estimated: 4.2.2 used the (unstated) default; typical cam-and-pawl
  bias_ratio_rear: 2.5      # [-] estimated, as front

coupling:                   # Haldex LSC, thesis 3.4 (equations: dil_app/vehicle/coupling.py)
  type: haldex
  Kc: 7.89e5                # [MBengt rpm^2 / MPa] 3.4, constant from Haldex
  clutch_faces: 8           # [-] 3.4
  friction: 0.12            # [-] estimated: wet multi-plate clutch in oil, 0.10-0.14
  effective_radius: 0.055   # [m] estimated: mean radius of a ~130 mm plate pack
  piston_area: 2.5e-3       # [m^2] estimated: ~56 mm slave piston
  torque_cap: 300.0         # [N m] 3.4, relief valve protecting the clutches
  pressure_law: square      # reading of eq. 3.1: Pc = Cc dn^2 / Kc (square: the "2" the text shows
                            # above it) or Pc = Cc dn / Kc (linear: torque / speed difference is the
                            # "stiffness", as 3.4 defines it); dil_app/vehicle/coupling.py
  max_stiffness: 5000.0     # [MBengt] 3.7, command saturation
  hydraulic_lag: 0.06       # [s] estimated: first-order pressure build-up of the electro-hydraulic pump
  inertia_in: 1.72e-3       # [kg m^2] table 4.3 "Coupling In"
  inertia_out: 1.62e-3      # [kg m^2] table 4.3 "Coupling Out"

brakes:                     # linear pedal -> pressure -> torque model, 4.2.8
  pedal_force_max: 500.0    # [N] 4.2.8, design intent
  pedal_ratio: 4.0          # [-] estimated: usual FSAE pedal ratio
  front_bias: 0.66          # [-] 4.2.8, static front torque bias (balance bar, equal master cylinders)
  master_cylinder_area: 2.85e-4   # [m^2] estimated: 3/4 in bore; front peak 4.63 MPa (672 psi),
                                  # under the 711 psi design maximum of 3.2.2
  torque_per_pressure_front: 120.0  # [N m/MPa] estimated as 4.2.8 did: enough to lock all
  torque_per_pressure_rear: 120.0   # [N m/MPa] wheels at peak pressure on the 0.8 road

steering:                   # 4.2.7
  rack_ratio: 92.6          # [rad/m] steering-wheel rotation per rack travel, 4.2.7
  rack_to_wheel: 19.07      # [rad/m] road-wheel angle per rack travel (overall 4.85), 4.2.7
  max_angle: 100.0          # [deg] +-100 deg of steering-wheel travel (200 deg in all, 3.2.1)
  ackermann: 0.0            # [-] 0 = parallel steer: the thesis's linear model (4.2.7)
  # What the driver feels (force feedback only; the model does not read these, so the car's
  # motion is unchanged). The thesis models the steering as a pure ratio (4.2.7) and gives no
  # geometry: every value below is estimated, mid-range for an FSAE car of this era.
  caster_angle: 5.0         # [deg] estimated, FSAE 3-7 deg (light steering with some self-centring)
  kingpin_inclination: 6.0  # [deg] estimated, FSAE 4-8 deg (an upright inside a 13 in wheel)
  mechanical_trail: 0.015   # [m] estimated, FSAE 10-25 mm (5 deg caster, little spindle offset)
  scrub_radius: 0.020       # [m] estimated, FSAE 0-40 mm (a 13 in wheel leaves little room inboard)
  friction_torque: 0.5      # [N m] estimated at the steering wheel, 0.2-1.0 (rack bushes, column U-joints)
  damping: 0.05             # [N m s/rad] estimated at the steering wheel, 0.02-0.15 (no damper fitted)

aero:                       # disabled as in 4.2.9; set drag_area / lift_area to enable
  drag_area: 0.0            # [m^2] 4.2.9: off
  lift_area: 0.0            # [m^2] 4.2.9: off
  air_density: 1.2          # [kg/m^3] ISA sea level
  center_of_pressure: [1.3, 0.0, 0.3]  # [m] estimated, only used when aero is on

numerics:
  dt: 0.001                 # [s] 1 kHz model step (ARCHITECTURE.md)
  substeps: 1               # [-] sub-steps per model step (1 is stable for this car; see tests)
  low_speed: 1.0            # [m/s] below this the tire low-speed damping fades in (MF-Tyre VXLOW idea)
