base: ../../vehicles/fs_racecar.yaml
body: {mass: -5.0}
