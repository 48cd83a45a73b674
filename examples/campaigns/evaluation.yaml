# The evaluation: the baselines a practitioner would fly against the full method, on the
# figure-8 and both landings, under the law that generated D_meta (in-class) and four
# truths it never saw, each run with its own wind, truth draw and sensor noise, 12 seeds
# (0-11: the tuning search flew seeds 1000 on),
# RTI at 50 Hz. Ratios are paired against ml-mpc on the same seed (same wind and noise).
#
#     drake-mlmpc campaign examples/campaigns/evaluation.yaml
name: evaluation
output: out/evaluation.csv
configurations: [nominal, nominal-pid, offset-free, ml-cbac, ml-mpc]
reference: ml-mpc
backend: rti
seeds: 12
scenarios:
  # One lap; wind speeds anywhere in 4-13 m/s (D_meta flew 0, 3, 6, 9, 12, 14), any direction.
  - preset: figure8
    name: figure8
    duration: 8.0
    winds: [{speed: [4.0, 13.0], direction: random}]
  # The landings in a light wind: here the ground effect is the state-dependent force.
  - preset: landing_ground
    name: landing_ground
    winds: [{speed: [3.0, 6.0], direction: random}]
  - preset: landing_platform
    name: landing_platform
    winds: [{speed: [3.0, 6.0], direction: random}]
truths:
  - {name: in-class}
  # Rotor drag linear in the body-frame airspeed plus translational lift.
  - {name: aero-shift, truth: {kind: aero-shift}}
  # Dryden turbulence (MIL-F-8785C, low altitude) on the mean wind.
  - {name: dryden, truth: {kind: dryden, turbulence: {choice: [light, moderate]}}}
  # A 1 - cos gust up to the drawn speed, or a sinusoid at 0.1-1 Hz around it.
  - name: gusts
    wind:
      choice:
        - {kind: gust, speed_before: {uniform: [0.0, 3.0]}, start_time: {uniform: [1.0, 4.0]},
           duration: {uniform: [1.0, 3.0]}}
        - {kind: sinusoid, amplitude: {uniform: [1.0, 3.0]}, frequency: {uniform: [0.1, 1.0]}}
  # A heavier vehicle (+10 % or +20 % mass, +20 % inertia) than every controller believes.
  - name: mismatch
    true_quadrotor: {mass: {choice: [1.1, 1.2]}, inertia: [0.00984, 0.00984, 0.01788]}
# Measurement noise of a motion-capture-grade state estimate, on in every run.
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
# The vehicle model its recorded numbers were measured on (version 0.9's; the realistic
# vehicle, the default since 0.10, is flown in examples/campaigns/vehicle-realistic.yaml).
vehicle: ideal
