# Imported by `dil import-course` from the cone map small_track.csv (sha256 beac39083dd17eb1...).
# Source: eufs_tracks/csv/small_track.csv of the EUFS simulator
# (github.com/QUT-Motorsport/eufs_sim, commit 7e60315; originally Edinburgh University Formula
# Student's eufs_sim), MIT licence, Copyright (c) 2020 Edinburgh University Formula Student.
# 35 blue (left), 38 yellow (right), 4 orange cones; closed.
# The centreline: midpoints between the two sides' centripetal Catmull-Rom curves through their
# cones, every 1 m, fitted with straights and arcs (dil_app/track/fit.py).
# Road width: as wide as the cones allow: 3.10 m (cones allow 2 x (nearest cone centre 1.685 m -
# half cone base 0.114 m) = 3.142 m, rounded down to 5 cm).
# Friction as the 2007 autocross (thesis 4.3.0.5). The cones stand where the map has them.
# Fit: 15 segments (1 straights, 14 arcs), centreline 150.1 m; the 151 points lie at most 0.065 m
# (rms 0.031 m) from it.
name: "EUFS small track"
description: "imported from small_track.csv: 1 straights, 14 arcs, road 3.10 m"
start_pose: {x: -1.3973, y: -0.0437, heading: 0.014113}
road: {width: 3.10, margin_width: 6.0, mu_road: 0.8, mu_margin: 0.7, mu_outside: 0.5}
cones:
  spacing: 0
  left:
    - [10.070, 1.470]
    - [14.070, 1.670]
    - [17.850, 2.520]
    - [20.750, 3.870]
    - [23.570, 6.190]
    - [25.680, 9.180]
    - [27.100, 12.650]
    - [27.960, 16.420]
    - [28.420, 20.920]
    - [28.380, 25.490]
    - [27.800, 29.390]
    - [26.750, 32.480]
    - [24.760, 35.450]
    - [22.430, 37.230]
    - [19.590, 38.140]
    - [16.930, 38.160]
    - [13.000, 37.030]
    - [9.690, 35.160]
    - [6.110, 32.370]
    - [2.730, 29.440]
    - [-0.750, 26.800]
    - [-5.170, 24.360]
    - [-9.410, 22.440]
    - [-13.130, 20.610]
    - [-16.570, 18.350]
    - [-19.310, 15.660]
    - [-20.770, 13.210]
    - [-21.390, 10.300]
    - [-20.970, 8.040]
    - [-19.400, 5.650]
    - [-16.770, 3.750]
    - [-13.360, 2.500]
    - [-9.540, 1.890]
    - [-5.010, 1.720]
    - [-0.000, 1.750]
  right:
    - [9.430, -2.020]
    - [13.850, -1.870]
    - [18.350, -1.000]
    - [21.430, 0.240]
    - [24.720, 2.450]
    - [27.380, 5.330]
    - [29.590, 9.260]
    - [30.790, 12.840]
    - [31.670, 17.690]
    - [31.960, 21.980]
    - [31.820, 26.370]
    - [31.040, 30.840]
    - [29.920, 33.960]
    - [27.750, 37.350]
    - [25.230, 39.630]
    - [22.140, 41.140]
    - [17.950, 41.730]
    - [14.360, 41.220]
    - [10.900, 39.920]
    - [7.130, 37.640]
    - [3.320, 34.590]
    - [-0.430, 31.370]
    - [-3.610, 29.130]
    - [-7.220, 27.260]
    - [-12.160, 25.030]
    - [-15.490, 23.290]
    - [-19.350, 20.610]
    - [-22.070, 17.820]
    - [-24.000, 14.560]
    - [-24.790, 11.730]
    - [-24.650, 8.150]
    - [-23.260, 4.880]
    - [-20.830, 2.230]
    - [-17.710, 0.310]
    - [-14.200, -0.900]
    - [-9.860, -1.600]
    - [-5.010, -1.780]
    - [0.000, -1.750]
  orange:
    - [6.390, 1.580]
    - [6.250, -1.910]
    - [4.400, 1.670]
    - [4.250, -1.830]
timing: {start_line: 6.72}
closed: true
segments:
  - turn_right: {radius: 157.4190, angle: 4.04251}
  - turn_left: {radius: 23.0559, angle: 24.93080}
  - turn_left: {radius: 14.5790, angle: 40.57088}
  - turn_left: {radius: 26.0689, angle: 20.36768}
  - turn_left: {radius: 45.3294, angle: 14.11975}
  - turn_left: {radius: 15.6649, angle: 34.44011}
  - turn_left: {radius: 10.3143, angle: 56.41242}
  - turn_left: {radius: 18.4435, angle: 31.95596}
  - straight: {length: 8.8187}
  - turn_right: {radius: 32.8848, angle: 17.80842}
  - turn_left: {radius: 48.0478, angle: 12.82461}
  - turn_left: {radius: 14.2634, angle: 35.30284}
  - turn_left: {radius: 8.2263, angle: 71.18063}
  - turn_left: {radius: 16.5726, angle: 34.17473}
  - turn_left: {radius: 99.2750, angle: 5.57047}
