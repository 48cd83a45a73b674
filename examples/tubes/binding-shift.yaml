# The shipped tube under conditions its calibration did not include (no guarantee holds,
# and tube: auto would fly the heuristic tube here: it is asked for by name): moderate
# Dryden turbulence on the mean wind, a 1 - cos gust, and a vehicle 20 % heavier than the
# model believes, 20 seeds per course and truth.
#
#     drake-mlmpc tube test examples/tubes/binding-shift.yaml
name: tube-binding-shift
output: out/tube-binding-shift.csv
configurations: [ml-mpc]
backend: rti
seeds: {start: 6000, count: 20}
scenarios:
  - {preset: pillar, name: pillar, mpc: {tube: calibrated},
     winds: [{speed: [0.0, 12.0], direction: random}]}
  - {preset: passage, name: passage, mpc: {tube: calibrated},
     winds: [{speed: [0.0, 12.0], direction: random}]}
truths:
  - {name: dryden, truth: {kind: dryden, turbulence: moderate}}
  - name: gust
    wind: {kind: gust, speed_before: {uniform: [0.0, 3.0]}, start_time: {uniform: [1.0, 4.0]},
           duration: {uniform: [1.0, 3.0]}}
  - {name: heavier, true_quadrotor: {mass: 1.2}}
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
tube:
  files: [drake_mlmpc/data/tube_obstacles.npz]
# The vehicle model its recorded numbers were measured on (version 0.9's; the realistic
# vehicle, the default since 0.10, is flown in examples/campaigns/vehicle-realistic.yaml).
vehicle: ideal
