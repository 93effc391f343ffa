base: ../../vehicles/fs_racecar.yaml
tires: {scaling: {LMUY: 1.0e+300}}
