base: ../../vehicles/fs_racecar.yaml
steering: {mechanical_trail: 25.0}   # mm typed as m: refused, not felt
