base: ../../vehicles/fs_racecar.yaml
engine: {full_throttle: [[0, 15.0], [8500, 1.0e+300], [15000, 22.0]]}
