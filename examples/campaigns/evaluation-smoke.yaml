# The evaluation's grid in miniature (one seed, one second of the figure-8), to try it and
# to keep it working:
#
#     drake-mlmpc campaign examples/campaigns/evaluation-smoke.yaml --workers 2
name: evaluation-smoke
output: out/evaluation-smoke.csv
configurations: [nominal, nominal-pid, offset-free, ml-cbac, ml-mpc]
reference: ml-mpc
backend: rti
seeds: 1
scenarios:
  - preset: figure8
    name: figure8
    duration: 1.0
    winds: [{speed: [4.0, 13.0], direction: random}]
truths:
  - {name: in-class}
  - {name: aero-shift, truth: {kind: aero-shift}}
  - {name: dryden, truth: {kind: dryden, turbulence: {choice: [light, moderate]}}}
  - name: gusts
    wind:
      choice:
        - {kind: gust, speed_before: {uniform: [0.0, 3.0]}, start_time: {uniform: [0.2, 0.5]},
           duration: {uniform: [0.3, 0.6]}}
        - {kind: sinusoid, amplitude: {uniform: [1.0, 3.0]}, frequency: {uniform: [0.1, 1.0]}}
  - name: mismatch
    true_quadrotor: {mass: {choice: [1.1, 1.2]}, inertia: [0.00984, 0.00984, 0.01788]}
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
# The vehicle model its recorded numbers were measured on (version 0.9's; the realistic
# vehicle, the default since 0.10, is flown in examples/campaigns/vehicle-realistic.yaml).
vehicle: ideal
