base: ../../vehicles/fs_racecar.yaml
engine: {rev_limit: 1.0e+9}
