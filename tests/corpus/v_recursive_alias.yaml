base: ../../vehicles/fs_racecar.yaml
description: &d [1, *d]
