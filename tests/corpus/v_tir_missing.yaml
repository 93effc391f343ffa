base: ../../vehicles/fs_racecar.yaml
tires: {file: no_such_tire.tir}
