# A short seeded maneuver for the golden recording of tests/data (tests/data/README.md):
# 40 km/h in 2nd, a 60 deg step steer at 0.3 s held to the end at 1.5 s.
name: golden_step
description: golden recording (tests/data), a 1.5 s step steer from 40 km/h
direction: left
start: {speed: 40.0, gear: 2}   # [km/h]
road_mu: 0.8                    # [-] thesis 4.3.0.5
area_half_size: 200.0           # [m]
events:
  - at: 0.0
    label: go
    speed: {hold: 40.0}              # [km/h]
  - at: 0.3
    label: step
    steer: {to: 60.0, over: 0.2}    # [deg, s] thesis table 4.7's step
  - at: 1.5
    label: end
    end: true
