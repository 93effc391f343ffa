base: ../../vehicles/fs_racecar.yaml
body: {mass: .nan}
