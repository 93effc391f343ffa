# The checkable findings of chapter 5 of the thesis (B. Beacock, "Control System and Simulation
# Design for an All-Wheel-Drive Formula SAE Car Using a Neural Network Estimated Slip Angle
# Velocity", MSc thesis, University of Guelph, 2012), one entry each.
# Scored by `dil validate` (maneuvers; `--sessions` adds the autocross) and by `dil study`.
#
# Fields (dil_app/analysis/claims.py):
#   id, section (thesis section and page), quote (the thesis's words), claim (ours, one line);
#   maneuver: corner_exit | lane_change | step_steer (run left and right; `sides:` to narrow)
#     or session: autocross (the learning session of 5.1.4);
#   configs: the study's configurations: rwd passive ytc ydc ytdc svc-net svc-oracle. The
#     thesis's SVC ran on the network's estimate (3.6.6), so its claims name svc-net;
#   metric: {stat, signal, from, to}: stat peak | mean | end | time_to_peak | drop_after_peak |
#     rise_time | overshoot | oscillation (of |signal|), lost_control, lateral_deviation; for sessions
#     best_lap | laps_to_best | first_lap. signal beta | beta_rate | yaw_rate | ay | speed |
#     command. from/to: an event of the maneuver file plus seconds ("exit + 3"), or seconds;
#     a window in which the car lost control gives no value;
#   holds: is (lost_control) | above | below | near+tol | order (increasing/decreasing, in the
#     order of configs) | least | greatest | ratio_near+tol | difference_near+tol (two configs)
#     | within_pct_of+pct.
# Windows follow the thesis's figures: the corner exit's figures 5.1-5.2 end 3 s after the
# throttle (4-7 s), the step steer's 5.8-5.10 span the 4 s of the step (3.5-7.5 s), and the
# lane change's 5.3-5.5 the sine and the second after it (figure axes 4-7.5 s, sine from ~4.5 s).
# Tolerances are ours where the thesis gives none; each says so.

# Why the claims fail on our car, as measured (issue 13, 2026-12): each names the command that
# measures it again. A claim shows its diagnosis when it fails. These describe the current model,
# not the thesis: when the model changes, rerun the command and update them.
diagnoses:
  balance: &balance >-
    at the limit our car is held by its front axle: in every AWD run the front tires use 1.39-1.47
    of their load in side force and run 6-12 deg of slip angle (the tire peaks at 8.5-11) while
    the rear uses 0.94-1.25 at 2-4 deg, so the body slip stays 0.02-0.05 rad. The thesis's
    0.07-0.2 rad (past "peak slip angle", 5.1.1) needs the rear at or past its peak. Measured by
    the yaw-moment budget: on the corner exit's circle the rear LSD sends drive to the slower
    inner wheel (243 against 74 N, a -104 N m moment against the turn) and the loaded outer
    front wheel, steered ~0.2 rad, loses ~16 % of its lever, so the front carries more side
    force than its share of the weight; under acceleration the load moves rearward as well.
    Within their ranges no single guess takes the body slip of a completed run past 0.065 rad
    (LKY 1.3 the most; the other yaw-error reading gives YTDC 0.09 in the lane change, but spins
    it in the corner exit and the step steer) (`dil maneuver
    corner_exit_left --controller ytdc --balance 2:4`, `... step_steer_left --controller ytdc --balance`,
    `dil validate --tornado`)
  authority: &authority >-
    the coupling's authority ends near 300 MBengt: above it the car no longer changes (peak
    slip within 0.001 rad, speed within 0.3 km/h from 300 to 5000), and locked the front
    takes at most 33-37 % of the axle torque because the unloaded inner front wheel spins under
    the 2.5 bias LSD; YTC, YDC and YTDC command 2000-5000 MBengt and SVC 450-550, so all four
    drive like a locked centre (`dil validate --authority`); with eq. 3.1 read as linear
    (`--set fs_racecar:coupling.pressure_law=linear`) 5000 MBengt passes 8 N m per rad/s and
    the commands differ: SVC's lane-change slip rises to 0.08-0.09 rad, YTDC's stays 0.02
  ytc_saturates: &ytc_saturates >-
    YTC's error (r_ref - r) sgn(ay) stays positive through every maneuver: at the limit our car
    yaws ~0.2-1.0 rad/s less than the neutral reference (see balance), so YTC sits at 5000
    MBengt and the centre is locked (the thesis's YTDC released it and let the slip grow). With
    the other reading of the error YTDC lets the lane change's slip grow to 0.09-0.11 rad
    (nearer the thesis's 0.16) but spins in the step steer, and YTC alone spins in the lane
    change: 5 of 31 hold against 8 (`dil validate --set ecu.estimators.yaw_error="measured -
    target"`, `--authority`)
  speed: &speed >-
    at the driver's 4 m/s^2 (figures 5.9-5.10's pace) our sine runs from 47 to 72 km/h. The
    thesis's 7.8-8.3 m is what a sine of lateral acceleration at the grip moves a car sideways
    (a T^2 / 2 pi = 7.9 m at 12.4 m/s^2, T = 2 s; also the kinematic figure at 40 km/h); ours
    is held at the grip through most of each half period (a square wave: a T^2 / 4 = 12.4 m)
    and moves 10.5-10.7 m; the SVC command and slip-angle velocity grow with the speed likewise.
    Keeping "accelerate" inside the friction circle does not change it (`dil validate --set
    driver.grip_fraction=1`: 10.6-10.8 m)
  pace: &pace >-
    with the driver at 4 m/s^2 (the step steer's pace, figures 5.9-5.10) our RWD drives the
    corner exit out at 36 km/h and stays in control; at full demand (`dil validate --set
    driver.accel_max=inf`) it spins, as the thesis's did ("maximize acceleration", 4.3.0.2,
    may mean the corner exit was driven harder than the step steer; one driver serves all
    three maneuvers here)
  open_spins: &open_spins >-
    with the coupling open our car spins in the lane change and the step steer and with 30
    MBengt or more it is stable (`dil validate --authority`); our RWD spins in the step steer
    at 53 km/h where the thesis's drove it: the rear-driven car at the limit of a front-limited
    car (see balance) has no margin left at the rear once the throttle adds drive
  grip: &grip >-
    our car reaches 13.0-13.4 m/s^2 in the step steer against the thesis's 12.4-12.8; LMUY 0.70
    (inside its range) gives ~12.2 but then the autocross best laps rise by 2-3 % over table
    5.1: with our autopilot the thesis's lap times and its maneuver grip cannot both be met by
    the friction scale (`dil validate --sessions --laps 30 --set tires.scaling.LMUY=0.70`)
  first_lap: &first_lap >-
    the autopilot's first lap is driven at 0.70 of its grip estimate (driver/autopilot.py
    grip_start, a guess): 74.6-75.0 s, 1.0-1.4 % above 73.891 s; alike across the
    configurations (within 0.35 s) as in the thesis (`dil validate --sessions`)
  laps: &laps >-
    three sessions per configuration that differ only by an imperceptible change to the
    autopilot (`dil study`; `dil validate --sessions --set autopilot.learn_rate=0.1001`, and
    `autopilot.edge_margin=1.051`) set best laps 0.20-0.25 s apart: SVC 65.77-65.97 s (the
    fastest each time, as the thesis's), RWD 65.98-66.15, passive 65.98-66.23, YTDC 66.16-66.35;
    laps to the best lap move by 10 or more (SVC 42-52, YTDC 36-44). Only SVC's lead repeats:
    the thesis's YTDC, RWD and passive lie 0.2-0.43 s apart, at our noise floor, so one session
    cannot order them. A fixed command moves the best lap as little (0 MBengt 66.26 s, 5000
    MBengt 66.13 s: `dil autopilot --coupling 5000 --laps 55`). These figures are of the
    autopilot before issue 18's learning rule. With it, five sessions per configuration (`dil
    validate --sessions --repeat 5`): SVC 64.51-64.65 s (spread 0.15), passive 64.50-64.63
    (0.13), YTDC 64.81-64.89 (0.08), RWD 64.92-64.94 (0.02); laps to the best SVC 24-28, passive
    26-28, YTDC 30-32, RWD 9-10. SVC and passive now overlap (SVC is the fastest in run 1 by
    0.03 s, passive in run 2): "SVC fastest" holds in the scored run within the noise, not beyond
    it; YTDC and RWD are 0.2-0.4 s slower in every run, and RWD, not SVC, learns quickest
  driver_pace: &driver_pace >-
    the learning autopilot of issue 18 (every bin gains by its margin or backs off by its excess;
    no coasting behind its braking curve) drives its own line within 0.6-1.7 % of that line's QSS
    lap: best laps 64.5-64.9 s, 1.9-3.1 % under table 5.1, so the thesis's IPG Driver left more
    on the course than ours does now (`dil evaluate-driver`; `dil validate --sessions`)

claims:
  # --------------------------------------------------------------- 5.1.1 corner exit (p. 71)
  - id: ce-rwd-loses
    section: "5.1.1, p. 71"
    quote: "The rear-wheel-drive vehicle configuration was not able to perform the maneuver."
    claim: RWD cannot drive the corner exit
    maneuver: corner_exit
    configs: [rwd]
    metric: {stat: lost_control}
    holds: {is: true}
    diagnosis: *pace

  - id: ce-others-complete
    section: "5.1.1, p. 71"
    quote: "three configurations were tested: yaw target and damping control, slip angle velocity
      control, and passive center coupling vehicle"
    claim: passive, YTDC and SVC drive the corner exit to its end in control
    maneuver: corner_exit
    configs: [passive, ytdc, svc-net]
    metric: {stat: lost_control}
    holds: {is: false}
    diagnosis: *pace
  - id: ce-ytdc-beyond-peak
    section: "5.1.1, p. 71; fig. 5.1"
    quote: "YTDC allowing a large slip angle to develop immediately after the throttle is applied
      at 4 s, which is well past peak slip angle"
    claim: with YTDC the body slip grows past 0.2 rad in the 3 s after the throttle
    maneuver: corner_exit
    configs: [ytdc]
    metric: {stat: peak, signal: beta, from: exit, to: exit + 3}
    holds: {above: 0.2}
    note: fig. 5.1's YTDC trace reaches about -0.25 rad by 7 s; "well past peak" read as > 0.2 rad
    diagnosis: *ytc_saturates
  - id: ce-svc-holds-007
    section: "5.1.1, p. 71"
    quote: "For slip velocity control, slip angle was held constant around 0.07 rad after throttle apply"
    claim: with SVC the body slip holds near 0.07 rad after the throttle
    maneuver: corner_exit
    configs: [svc-net]
    metric: {stat: mean, signal: beta, from: exit + 0.5, to: exit + 2.5}
    holds: {near: 0.07, tol: 0.02}
    note: tolerance ours (+-0.02 rad, fig. 5.1's SVC trace stays within it)
    diagnosis: *balance
  - id: ce-passive-back-to-zero
    section: "5.1.1, p. 71"
    quote: "The passive center coupling did not overshoot peak slip angle as much, but quickly
      reduced slip angle to zero."
    claim: the passive car's body slip is back near zero by the end of fig. 5.1 (3 s after the throttle)
    maneuver: corner_exit
    configs: [passive]
    metric: {stat: end, signal: beta, from: exit, to: exit + 3}
    holds: {below: 0.02}
    note: '"near zero" read as below 0.02 rad (ours)'
    diagnosis: *pace
  - id: ce-slip-order
    section: "5.1.1, p. 71; fig. 5.1"
    quote: "YTDC allowing a large slip angle ... passive center coupling did not overshoot peak slip angle as much"
    claim: peak body slip after the throttle, YTDC > passive
    maneuver: corner_exit
    configs: [ytdc, passive]
    metric: {stat: peak, signal: beta, from: exit, to: exit + 3}
    holds: {order: decreasing}
    diagnosis: *authority
  - id: ce-svc-least-slip-rate
    section: "5.1.1, p. 71; fig. 5.2"
    quote: "Peak slip velocity is significantly reduced"
    claim: SVC has the smallest peak slip-angle velocity after the throttle
    maneuver: corner_exit
    configs: [svc-net, ytdc, passive]
    metric: {stat: peak, signal: beta_rate, from: exit, to: exit + 3}
    holds: {least: svc-net}

  # --------------------------------------------------------------- 5.1.2 lane change (p. 73-76)
    diagnosis: *authority
  - id: lc-rwd-loses
    section: "5.1.2, p. 73"
    quote: "the rear-wheel-drive configuration was not able to perform the accelerating lane change maneuver"
    claim: RWD cannot drive the accelerating lane change
    maneuver: lane_change
    configs: [rwd]
    metric: {stat: lost_control}
    holds: {is: true}
  - id: lc-ydc-loses
    section: "5.1.2, p. 76"
    quote: "Yaw damping control alone was not able to perform the maneuver."
    claim: YDC alone cannot drive the lane change
    maneuver: lane_change
    configs: [ydc]
    metric: {stat: lost_control}
    holds: {is: true}
    diagnosis: *authority
  - id: lc-others-complete
    section: "5.1.2, p. 73-76"
    quote: "Slip velocity control shows a good balance between stability and responsiveness ...
      The passive center coupling was clearly most stable"
    claim: passive, YTC, YTDC and SVC drive the lane change in control
    maneuver: lane_change
    configs: [passive, ytc, ytdc, svc-net]
    metric: {stat: lost_control}
    holds: {is: false}
    diagnosis: *open_spins
  - id: lc-ytdc-peak-016
    section: "5.1.2, p. 73"
    quote: "a large peak slip angle of 0.16 rad on the steering switch back starting at 5.5 s"
    claim: YTDC's peak body slip in the lane change is about 0.16 rad
    maneuver: lane_change
    configs: [ytdc]
    metric: {stat: peak, signal: beta, from: sine, to: sine + 3}
    holds: {near: 0.16, tol: 0.03}
    note: tolerance ours (+-0.03 rad)
    diagnosis: *ytc_saturates
  - id: lc-svc-peak-008
    section: "5.1.2, p. 73"
    quote: "a moderate peak slip angle of 0.8 rad"
    claim: SVC's peak body slip in the lane change is about 0.08 rad
    maneuver: lane_change
    configs: [svc-net]
    metric: {stat: peak, signal: beta, from: sine, to: sine + 3}
    holds: {near: 0.08, tol: 0.02}
    note: printed 0.8 rad; fig. 5.3 tops out at 0.15 rad, so read as 0.08 rad; tolerance ours
    diagnosis: *balance
  - id: lc-passive-peak-004
    section: "5.1.2, p. 73"
    quote: "the lowest peak slip angle of 0.04 rad"
    claim: the passive car's peak body slip in the lane change is about 0.04 rad
    maneuver: lane_change
    configs: [passive]
    metric: {stat: peak, signal: beta, from: sine, to: sine + 3}
    holds: {near: 0.04, tol: 0.015}
    note: tolerance ours
    diagnosis: *balance
  - id: lc-slip-order
    section: "5.1.2, p. 73; fig. 5.3"
    quote: "YTDC ... large peak slip angle ... SVC moderate ... passive the lowest"
    claim: peak body slip in the lane change, YTDC > SVC > passive
    maneuver: lane_change
    configs: [ytdc, svc-net, passive]
    metric: {stat: peak, signal: beta, from: sine, to: sine + 3}
    holds: {order: decreasing}
    diagnosis: *authority
  - id: lc-svc-dev-83
    section: "5.1.2, p. 73; fig. 5.6"
    quote: "the best lateral deviation of 8.3 m"
    claim: SVC's lateral deviation over the lane change is about 8.3 m
    maneuver: lane_change
    configs: [svc-net]
    metric: {stat: lateral_deviation, from: sine, to: sine + 2}
    holds: {near: 8.3, tol: 1.0}
    note: tolerance ours (+-1 m, about 12 %)
    diagnosis: *speed
  - id: lc-passive-dev-78
    section: "5.1.2, p. 73; fig. 5.6"
    quote: "it had the least lateral movement of 7.8 m in the maneuver"
    claim: the passive car's lateral deviation is about 7.8 m
    maneuver: lane_change
    configs: [passive]
    metric: {stat: lateral_deviation, from: sine, to: sine + 2}
    holds: {near: 7.8, tol: 1.0}
    note: tolerance ours
    diagnosis: *speed
  - id: lc-dev-order
    section: "5.1.2, p. 73; fig. 5.6"
    quote: "the best lateral deviation of 8.3 m ... the least lateral movement of 7.8 m"
    claim: lateral deviation, SVC greatest and passive least of passive, YTDC, SVC
    maneuver: lane_change
    configs: [svc-net, ytdc, passive]
    metric: {stat: lateral_deviation, from: sine, to: sine + 2}
    holds: {order: decreasing}
    note: fig. 5.6 draws YTDC between the two
    diagnosis: *speed
  - id: lc-svc-slip-rate-015
    section: "5.1.2, p. 73; fig. 5.4"
    quote: "Slip velocity was clearly controlled, and contained between +/-0.15 rad/s"
    claim: with SVC the slip-angle velocity stays within 0.15 rad/s over the lane change
    maneuver: lane_change
    configs: [svc-net]
    metric: {stat: peak, signal: beta_rate, from: sine, to: sine + 3}
    holds: {below: 0.15}
    diagnosis: *speed
  - id: lc-passive-least-yaw
    section: "5.1.2, p. 73; fig. 5.5"
    quote: "This was also evident in low peak yaw rates shown in Figure 5.5"
    claim: the passive car has the lowest peak yaw rate of passive, YTDC, SVC
    maneuver: lane_change
    configs: [passive, ytdc, svc-net]
    metric: {stat: peak, signal: yaw_rate, from: sine, to: sine + 3}
    holds: {least: passive}
    diagnosis: *authority
  - id: lc-svc-command-100
    section: "5.1.2, p. 76; fig. 5.7"
    quote: "The slip velocity control had a much smoother and constant output function and did
      not peak above 100 MBengt."
    claim: SVC's coupling command stays at or below 100 MBengt in the lane change
    maneuver: lane_change
    configs: [svc-net]
    metric: {stat: peak, signal: command, from: sine, to: sine + 3}
    holds: {below: 100.0}
    diagnosis: *speed
  - id: lc-ytc-ydc-command-1000
    section: "5.1.2, p. 76; fig. 5.7"
    quote: "Both YTC and YDC contributed to large spikes of coupling control command above 1000 MBengt"
    claim: YTC's and YDC's commands spike above 1000 MBengt in the lane change
    maneuver: lane_change
    configs: [ytc, ydc]
    metric: {stat: peak, signal: command, from: sine, to: sine + 3}
    holds: {above: 1000.0}

  # --------------------------------------------------------------- 5.1.3 step steer (p. 76-78)
  - id: ss-all-complete
    section: "5.1.3, p. 76-78"
    quote: "The RWD configuration is a good reference for ideal yaw rate rise time in the
      accelerating step steer test"
    claim: RWD, passive, YTDC and SVC drive the step steer in control
    maneuver: step_steer
    configs: [rwd, passive, ytdc, svc-net]
    metric: {stat: lost_control}
    holds: {is: false}
    diagnosis: *open_spins
  - id: ss-svc-matches-rwd-rise
    section: "5.1.3, p. 77; fig. 5.9"
    quote: "SVC is able to match the RWD yaw rate rise time"
    claim: SVC's yaw-rate rise time is within 20 % of RWD's
    maneuver: step_steer
    configs: [svc-net, rwd]
    metric: {stat: rise_time, signal: yaw_rate, from: step, to: centre}
    holds: {ratio_near: 1.0, tol: 0.2}
    note: tolerance ours (20 %)
    diagnosis: *open_spins
  - id: ss-ytdc-overshoot-012
    section: "5.1.3, p. 77; fig. 5.8"
    quote: "YTDC has a very large slip angle overshoot to 0.12 rad"
    claim: YTDC's body slip overshoots to about 0.12 rad after the step
    maneuver: step_steer
    configs: [ytdc]
    metric: {stat: peak, signal: beta, from: step, to: centre}
    holds: {near: 0.12, tol: 0.03}
    note: tolerance ours
    diagnosis: *ytc_saturates
  - id: ss-slip-order
    section: "5.1.3, p. 77; fig. 5.8"
    quote: "YTDC has a very large slip angle overshoot ... the response [of SVC] is overdamped"
    claim: peak body slip after the step, YTDC > SVC
    maneuver: step_steer
    configs: [ytdc, svc-net]
    metric: {stat: peak, signal: beta, from: step, to: centre}
    holds: {order: decreasing}
    diagnosis: *authority
  - id: ss-ytdc-ay-drops
    section: "5.1.3, p. 77; fig. 5.10"
    quote: "it spikes to 12.8 m/s but then drops to 11.2 m/s on the oscillation"
    claim: YTDC's lateral acceleration falls back by more than 1 m/s^2 after its peak
    maneuver: step_steer
    configs: [ytdc]
    metric: {stat: drop_after_peak, signal: ay, from: step, to: centre}
    holds: {above: 1.0}
    note: 'the drop in the thesis is 1.6 m/s^2; "more than 1" is ours'
  - id: ss-svc-ay-steady
    section: "5.1.3, p. 77; fig. 5.10"
    quote: "SVC only takes 250 ms longer to reach peak lateral acceleration of 12.4 m/s but holds that value steady"
    claim: SVC's lateral acceleration falls back by less than 0.5 m/s^2 after its peak
    maneuver: step_steer
    configs: [svc-net]
    metric: {stat: drop_after_peak, signal: ay, from: step, to: centre}
    holds: {below: 0.5}
    note: bound ours
    diagnosis: *grip
  - id: ss-ytdc-peak-ay-128
    section: "5.1.3, p. 77"
    quote: "it spikes to 12.8 m/s"
    claim: YTDC's peak lateral acceleration after the step is about 12.8 m/s^2
    maneuver: step_steer
    configs: [ytdc]
    metric: {stat: peak, signal: ay, from: step, to: centre}
    holds: {near: 12.8, tol: 0.4}
    note: tolerance ours (about 3 %)
  - id: ss-svc-peak-ay-124
    section: "5.1.3, p. 77"
    quote: "peak lateral acceleration of 12.4 m/s"
    claim: SVC's peak lateral acceleration after the step is about 12.4 m/s^2
    maneuver: step_steer
    configs: [svc-net]
    metric: {stat: peak, signal: ay, from: step, to: centre}
    holds: {near: 12.4, tol: 0.4}
    note: tolerance ours
    diagnosis: *grip
  - id: ss-svc-ay-250ms-later
    section: "5.1.3, p. 77; fig. 5.10"
    quote: "SVC only takes 250 ms longer to reach peak lateral acceleration"
    claim: SVC reaches its peak lateral acceleration about 0.25 s after YTDC
    maneuver: step_steer
    configs: [svc-net, ytdc]
    metric: {stat: time_to_peak, signal: ay, from: step, to: centre}
    holds: {difference_near: 0.25, tol: 0.15}
    note: tolerance ours
    diagnosis: *authority
  - id: ss-ytdc-underdamped
    section: "5.1.3, p. 77; fig. 5.9"
    quote: "a subsequent oscillation on both slip angle and yaw rate ... underdamped response"
    claim: the yaw rate oscillates more after the step with YTDC than with SVC
    maneuver: step_steer
    configs: [ytdc, svc-net]
    metric: {stat: oscillation, signal: yaw_rate, from: step, to: centre}
    holds: {order: decreasing}
    note: >-
      oscillation = the swing of |yaw rate| after its peak beyond its net change; an overshoot
      against a settled value is no measure here, the yaw rate sagging as the car speeds up

  # --------------------------------------------------------------- 5.1.4 autocross (p. 79)
    diagnosis: *ytc_saturates
  - id: ax-svc-fastest
    section: "5.1.4, table 5.1, p. 79"
    quote: "not only was SVC fastest"
    claim: SVC sets the fastest best autocross lap
    session: autocross
    configs: [svc-net, ytdc, rwd, passive]
    metric: {stat: best_lap}
    holds: {least: svc-net}
    diagnosis: *laps
  - id: ax-best-order
    section: "5.1.4, table 5.1, p. 79"
    quote: "SVC 65.810, YTDC 65.955, RWD 66.154, passive 66.581"
    claim: best autocross lap, SVC < YTDC < RWD < passive
    session: autocross
    configs: [svc-net, ytdc, rwd, passive]
    metric: {stat: best_lap}
    holds: {order: increasing}
    diagnosis: *laps
  - id: ax-best-1pct
    section: "table 5.1, p. 79"
    quote: "Passive 66.581, RWD 66.154, YTDC 65.955, SVC 65.810"
    claim: each best lap within 1 % of table 5.1
    session: autocross
    configs: [passive, rwd, ytdc, svc-net]
    metric: {stat: best_lap}
    holds: {within_pct_of: {passive: 66.581, rwd: 66.154, ytdc: 65.955, svc-net: 65.810}, pct: 1.0}
    diagnosis: *driver_pace
  - id: ax-svc-learns-fastest
    section: "5.1.4, table 5.1, p. 79"
    quote: "also quickest for IPG driver to learn minimum laptime"
    claim: SVC takes the fewest laps to its best lap
    session: autocross
    configs: [svc-net, ytdc, rwd, passive]
    metric: {stat: laps_to_best}
    holds: {least: svc-net}
    diagnosis: *laps
  - id: ax-first-lap
    section: "5.1.4, p. 79"
    quote: "Each configuration had an identical initial laptime of 73.891 s."
    claim: each first lap within 2 % of 73.891 s
    session: autocross
    configs: [passive, rwd, ytdc, svc-net]
    metric: {stat: first_lap}
    holds: {within_pct_of: {passive: 73.891, rwd: 73.891, ytdc: 73.891, svc-net: 73.891}, pct: 2.0}
    note: tolerance ours
    diagnosis: *first_lap
