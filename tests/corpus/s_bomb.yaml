vehicle: fs_racecar
run: {maneuver: step_steer_left}
parameters:
  body.mass: {normal: {mean: 207.0, sd: 1.0}}
samples: 2
description: [&a0 ["lol","lol","lol","lol","lol","lol","lol","lol","lol"], &a1 [*a0,*a0,*a0,*a0,*a0,*a0,*a0,*a0,*a0], &a2 [*a1,*a1,*a1,*a1,*a1,*a1,*a1,*a1,*a1], &a3 [*a2,*a2,*a2,*a2,*a2,*a2,*a2,*a2,*a2], &a4 [*a3,*a3,*a3,*a3,*a3,*a3,*a3,*a3,*a3], &a5 [*a4,*a4,*a4,*a4,*a4,*a4,*a4,*a4,*a4], &a6 [*a5,*a5,*a5,*a5,*a5,*a5,*a5,*a5,*a5], &a7 [*a6,*a6,*a6,*a6,*a6,*a6,*a6,*a6,*a6], &a8 [*a7,*a7,*a7,*a7,*a7,*a7,*a7,*a7,*a7]]
