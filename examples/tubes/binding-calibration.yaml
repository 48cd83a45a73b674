# The shipped tube (drake_mlmpc/data/tube_obstacles.npz): the full method on RTI at 50 Hz
# over the two binding courses (a pillar on the path, a narrow passage the inflated body
# just fits), each run with its own wind (0-12 m/s, any horizontal direction) and sensor
# noise, under the law that generated D_meta. The score is the flown path's (score: flown);
# the calibration is a fixed point: every flight flies a tube, step i's flights fly
# margin q_i and give q_(i+1), the first steps on the first 50 seeds, the last on all 200
# (400 runs), flying the last step's margin.
#
#     drake-mlmpc tube calibrate examples/tubes/binding-calibration.yaml
name: tube-binding-calibration
output: out/tube-binding-calibration.csv
configurations: [ml-mpc]
backend: rti
seeds: {start: 0, count: 200}
scenarios:
  - {preset: pillar, name: pillar, winds: [{speed: [0.0, 12.0], direction: random}]}
  - {preset: passage, name: passage, winds: [{speed: [0.0, 12.0], direction: random}]}
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
tube:
  delta: 0.05
  score: flown
  output: drake_mlmpc/data/tube_obstacles.npz
  fixed_point: {start: 0.05, step_seeds: 50, tolerance: 0.003, max_steps: 4}
# The vehicle model its recorded numbers were measured on (version 0.9's; the realistic
# vehicle, the default since 0.10, is flown in examples/campaigns/vehicle-realistic.yaml).
vehicle: ideal
