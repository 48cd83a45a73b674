# The four obstacle courses of courses.yaml written for version 0.6's code (which has no
# pillar or passage preset: they are the obstacle course's preset with its obstacles
# replaced), to fly the same seeds and winds with it: its clearances are the centre's,
# and docs/tube.md subtracts the 0.29 m body from them.
#
#     git worktree add ../v0.6 6127381 && cd ../v0.6
#     drake-mlmpc campaign ../drake-mlmpc/examples/tubes/courses-before.yaml --workers 2
name: tube-courses-before
output: out/tube-courses-before.csv
configurations: [ml-mpc, ml-mpc-paper]
backend: rti
seeds: {start: 9000, count: 25}
scenarios:
  - {preset: obstacles, name: obstacles, winds: [{speed: [0.0, 12.0], direction: random}]}
  - {preset: gap, name: gap, winds: [{speed: [4.0, 10.0]}]}
  - {preset: obstacles, name: pillar, winds: [{speed: [0.0, 12.0], direction: random}],
     obstacles: [{centre: [0.0, 0.05, 1.0], radius: 0.2, kind: cylinder}]}
  - {preset: obstacles, name: passage, winds: [{speed: [0.0, 12.0], direction: random}],
     obstacles: [{centre: [0.0, 0.65, 1.0], radius: 0.3, kind: cylinder},
                 {centre: [0.0, -0.65, 1.0], radius: 0.3, kind: cylinder}]}
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
# The vehicle model its recorded numbers were measured on (version 0.9's; the realistic
# vehicle, the default since 0.10, is flown in examples/campaigns/vehicle-realistic.yaml).
vehicle: ideal
