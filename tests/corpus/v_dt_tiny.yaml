base: ../../vehicles/fs_racecar.yaml
numerics: {dt: 1.0e-300}
