name: corpus course
road: {width: 1.0e+9}
segments:
  - straight: {length: 100.0}
