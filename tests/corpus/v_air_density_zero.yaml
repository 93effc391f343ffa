base: ../../vehicles/fs_racecar.yaml
aero: {air_density: 0.0}
