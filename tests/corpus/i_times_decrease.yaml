duration: 1.0
throttle: [[0.5, 0.0], [0.2, 1.0]]
