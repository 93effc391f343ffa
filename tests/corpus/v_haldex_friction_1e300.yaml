base: ../../vehicles/fs_racecar.yaml
coupling: {friction: 1.0e+300}
