base: ../../vehicles/fs_racecar.yaml
geometry: {wheelbase: 1.0e+9}
