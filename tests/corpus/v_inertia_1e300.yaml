base: ../../vehicles/fs_racecar.yaml
driver: {inertia: [3.7, 1.0e+300, 8.0]}
