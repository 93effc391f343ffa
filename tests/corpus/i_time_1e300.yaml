duration: 1.0
throttle: [[1.0e+300, 0.5]]
