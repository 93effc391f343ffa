base: ../../vehicles/fs_racecar.yaml
bodyy: {mass: 207.0}
