name: corpus
start: {speed: 0.0, gear: 1}
events:
  - at: 0.0
    speed: accelerate
  - at: 1.0
    steer: {to: 1.0e+9, over: 0.2}
  - at: 5.0
    end: true
