name: corpus course
road: {width: 4.0}
segments:
  []
