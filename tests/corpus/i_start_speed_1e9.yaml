duration: 1.0
start: {speed: 1.0e+9}
