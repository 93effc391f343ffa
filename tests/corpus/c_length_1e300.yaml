name: corpus course
road: {width: 4.0}
segments:
  - straight: {length: 1.0e+300}
