base: ../../vehicles/fs_racecar.yaml
body: {mass: 1.0e+300}
