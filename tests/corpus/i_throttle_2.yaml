duration: 1.0
throttle: [[0.0, 2.0]]
