base: ../../vehicles/fs_racecar.yaml
name: FS RaceCar
description: "café racer"
