duration: 1.0
gear: [[0.0, 9]]
