duration: 1.0e+9
