base: ../../vehicles/fs_racecar.yaml
body: {inertia: [1.0e-300, 94.0, 110.7]}
