base: ../../vehicles/fs_racecar.yaml
geometry: {wheelbase: 0.0}
