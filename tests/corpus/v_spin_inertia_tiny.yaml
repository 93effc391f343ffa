base: ../../vehicles/fs_racecar.yaml
front_corner: {spin_inertia: 1.0e-300}
