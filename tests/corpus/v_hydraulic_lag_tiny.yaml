base: ../../vehicles/fs_racecar.yaml
coupling: {hydraulic_lag: 1.0e-300}
