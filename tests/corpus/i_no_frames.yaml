duration: 1.0
throttle: []
