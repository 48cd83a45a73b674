# Every configuration on the ideal vehicle (0.9's: thrust as commanded, the state at once),
# each configuration with the library's values: version 0.9's for the
# configurations 0.9 had (its flights, bit for bit), the realistic vehicle's tuning for
# indi, indi-mpc and l1 (seeds 0-5). The figure-8 lap in 4-13 m/s, the figure-8 in a swinging
# wind and the ground landing, in-class and in moderate Dryden turbulence, with the
# campaigns' sensor noise; RTI at 50 Hz. Ratios are paired against ml-mpc on the same seed.
#
#     drake-mlmpc campaign examples/campaigns/vehicle-ideal.yaml
name: vehicle-ideal
output: out/vehicle-ideal.csv
configurations: [nominal, nominal-pid, offset-free, ml-cbac, ml-cbac-diff, ml-mpc-paper, ml-mpc, indi, indi-mpc, l1]
reference: ml-mpc
backend: rti
seeds: 6
scenarios:
  - preset: figure8
    name: figure8
    duration: 8.0
    winds: [{speed: [4.0, 13.0], direction: random}]
  - preset: figure8
    name: figure8-swinging
    duration: 8.0
    winds: [{speed: [6.0, 12.0], direction: random, kind: sinusoid, amplitude: 4.0,
             frequency: 0.4}]
  - preset: landing_ground
    name: landing_ground
    winds: [{speed: [3.0, 6.0], direction: random}]
truths:
  - {name: in-class}
  - {name: dryden, truth: {kind: dryden, turbulence: moderate}}
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
vehicle: ideal
