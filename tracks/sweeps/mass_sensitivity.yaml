# Lap-time sensitivity to body mass: the thesis's CarMaker study, appendix C.1.2-C.1.3
# (mass-AutocrossLaptimeSensitivity.tcl): 600 runs of the 2007 autocross, the body mass drawn
# each time from a normal distribution of mean 207 kg and standard deviation 25 kg
# (`set mean 207`, `set sd 25`, `set iters 600`), the driver re-learning the course each run
# (`Driver::StartAdaption basic`), lap time and the driver's learned lateral acceleration
# (`Driver.Learn.ayMax`) logged per run.
#
# body.mass is the sprung mass without the driver, 207 kg in table 4.5 (vehicles/fs_racecar.yaml),
# the thesis's mean. The thesis car's coupling in the study is not stated; we run the main
# vehicle file with the Haldex open (command 0), as `dil autopilot --coupling 0` does.
# Each run is a 30-lap learning session from the cautious start (about 13 s on one core here);
# `dil sweep mass_sensitivity --samples 40` runs the first 40 runs only (their masses are the
# same as in the full study, which then resumes from them).
name: autocross lap time vs body mass (thesis C.1.2)
vehicle: fs_racecar
controller: null
coupling: 0.0              # [MBengt] Haldex open
run:
  session: {course: autocross_2007, laps: 30}
parameters:
  body.mass: {normal: {mean: 207.0, sd: 25.0}}   # [kg] thesis C.1.2
samples: 600               # thesis C.1.2 (`set iters 600`)
seed: 207
out: runs/sweeps/mass_sensitivity.csv
report:
  x: body.mass
  y: [best_lap, learned_ay, peak_ay]
