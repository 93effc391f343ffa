base: ../../vehicles/fs_racecar.yaml
tires: {file: tir_bad_number.tir}
