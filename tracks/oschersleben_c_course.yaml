# Imported by `dil import-course` from the GPS track oschersleben_ccourse-ONTRACK.gpx (sha256
# 1d8f426cbd3e7abf...).
# Source: src/com/SIMRacingApps/Tracks/oschersleben_ccourse-ONTRACK.gpx of SIMRacingApps
# (github.com/SIMRacingApps/SIMRacingAppsServer, added in commit 874deea, copied from commit
# 57254f8; shipped as tracks/sources/oschersleben_ccourse-ONTRACK.gpx), Apache License 2.0,
# Copyright (C) 2015 - 2024 Jeffrey Gilliam. The Motorsport Arena Oschersleben's C course
# (iRacing's layout): a GPX route of 52 points drawn on a map in GPXEditor from the finish line
# round to it, a traced centreline, not a logged GPS track; its chords kink by 10-34 deg, so
# --tolerance 2.5 (a tangent-continuous chain cannot pass closer to the chords than 2.2 m; the
# first attempt at 0.1 m said so). Road width 10 m: estimated (not in the source; a permanent
# circuit's track, plausible 8-15 m); run: dil import-course
# tracks/sources/oschersleben_ccourse-ONTRACK.gpx --out tracks/oschersleben_c_course.yaml --width
# 10 --tolerance 2.5 --name "Oschersleben C course" --source TEXT --ship
# 52 track points, projected equirectangularly about lat 52.029340, lon 11.271158 deg (WGS 84
# radii of curvature there; dil_app/config/gpx_file.py gives its error), resampled every 1 m,
# fitted with straights and arcs (dil_app/track/fit.py). Closed; road 10 m wide (--width), cones
# every 5 m along its edges; friction as the 2007 autocross (thesis 4.3.0.5).
# Fit: 14 segments (5 straights, 9 arcs), centreline 1125.0 m; the 1127 points lie at most 1.653 m
# (rms 0.457 m) from it.
name: "Oschersleben C course"
description: "imported from oschersleben_ccourse-ONTRACK.gpx: 5 straights, 9 arcs, road 10.00 m"
start_pose: {x: -11.5081, y: 5.0673, heading: -1.774290}
road: {width: 10.00, margin_width: 6.0, mu_road: 0.8, mu_margin: 0.7, mu_outside: 0.5}
cones: {spacing: 5}
timing: {start_line: 0.30}
closed: true
segments:
  - straight: {length: 71.3396}
  - turn_left: {radius: 33.4674, angle: 53.93790}
  - turn_right: {radius: 51.2426, angle: 225.33903}
  - straight: {length: 155.2089}
  - turn_right: {radius: 10.8870, angle: 65.09508}
  - turn_left: {radius: 45.4591, angle: 69.68378}
  - turn_right: {radius: 74.7878, angle: 104.27066}
  - straight: {length: 161.2550}
  - turn_right: {radius: 24.8669, angle: 64.49952}
  - turn_right: {radius: 33.8560, angle: 114.94584}
  - straight: {length: 69.6414}
  - turn_left: {radius: 28.4000, angle: 43.09943}
  - straight: {length: 77.2099}
  - turn_left: {radius: 43.7902, angle: 47.42912}
