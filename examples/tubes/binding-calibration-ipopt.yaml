# The shipped Ipopt tube (drake_mlmpc/data/tube_obstacles_ipopt.npz): as
# binding-calibration.yaml, with Ipopt re-planning at 5 Hz: each plan is flown for 0.2 s,
# two knot intervals. Fewer flights (20 seeds per course, 40 runs; 10 per course in the
# first steps): an Ipopt flight costs about five RTI flights.
#
#     drake-mlmpc tube calibrate examples/tubes/binding-calibration-ipopt.yaml
name: tube-binding-calibration-ipopt
output: out/tube-binding-calibration-ipopt.csv
configurations: [ml-mpc]
backend: ipopt
seeds: {start: 0, count: 20}
scenarios:
  - {preset: pillar, name: pillar, winds: [{speed: [0.0, 12.0], direction: random}]}
  - {preset: passage, name: passage, winds: [{speed: [0.0, 12.0], direction: random}]}
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
tube:
  delta: 0.05
  score: flown
  output: drake_mlmpc/data/tube_obstacles_ipopt.npz
  fixed_point: {start: 0.04, step_seeds: 10, tolerance: 0.003, max_steps: 3}
# The vehicle model its recorded numbers were measured on (version 0.9's; the realistic
# vehicle, the default since 0.10, is flown in examples/campaigns/vehicle-realistic.yaml).
vehicle: ideal
