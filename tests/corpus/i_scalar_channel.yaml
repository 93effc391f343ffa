duration: 1.0
throttle: 0.5
