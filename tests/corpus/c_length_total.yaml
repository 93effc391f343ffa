name: corpus course
road: {width: 4.0}
segments:
  - straight: {length: 90000.0}
  - straight: {length: 90000.0}
  - straight: {length: 90000.0}
