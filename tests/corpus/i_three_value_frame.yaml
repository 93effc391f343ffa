duration: 1.0
throttle: [[0.0, 0.5, 1.0]]
