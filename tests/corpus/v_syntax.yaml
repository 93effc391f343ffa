base: ../../vehicles/fs_racecar.yaml
body: {mass: 207.0
engine: [
