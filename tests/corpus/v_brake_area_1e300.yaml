base: ../../vehicles/fs_racecar.yaml
brakes: {master_cylinder_area: 1.0e+300}
