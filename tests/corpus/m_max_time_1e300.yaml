max_time: 1.0e+300
name: corpus
start: {speed: 0.0, gear: 1}
events:
  - at: 0.0
    speed: accelerate
  - at: 5.0
    end: true
