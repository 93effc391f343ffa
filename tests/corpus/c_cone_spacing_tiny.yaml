name: corpus course
road: {width: 4.0}
cones: {spacing: 1.0e-9}
segments:
  - straight: {length: 100.0}
