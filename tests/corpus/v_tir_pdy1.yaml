base: ../../vehicles/fs_racecar.yaml
tires: {file: tir_pdy1_1e300.tir}
