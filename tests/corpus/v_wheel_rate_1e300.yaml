base: ../../vehicles/fs_racecar.yaml
suspension: {front: {wheel_rate: 1.0e+300}}
