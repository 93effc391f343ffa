name: corpus course
road: {width: 4.0}
segments:
  - hairpin: {radius: 5.0}
