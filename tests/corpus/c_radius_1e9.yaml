name: corpus course
road: {width: 4.0}
segments:
  - turn_left: {radius: 1.0e+9, angle: 90}
