base: ../../vehicles/fs_racecar.yaml
tires: {file: tir_fnomin_1e300.tir}
