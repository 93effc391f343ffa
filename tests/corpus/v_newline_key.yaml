base: ../../vehicles/fs_racecar.yaml
"body\nmass": 1
