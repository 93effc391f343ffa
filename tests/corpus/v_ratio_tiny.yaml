base: ../../vehicles/fs_racecar.yaml
gearbox: {ratios: [1.0e-300, 3.852]}
