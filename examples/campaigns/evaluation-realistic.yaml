# The evaluation on the realistic vehicle (the default since 0.10: rotors with their lag
# and limits through the mixer, an IMU, the state 10 ms late, carried to now with the IMU
# by the state predictor, the default since 0.13): every configuration at the values the
# tuning search chose on this vehicle (benchmarks/tuning.py, tuning seeds 1000-1005; 0.13:
# searched again with the predictor), on fresh seeds 0-5, under the law that generated
# D_meta (in-class) and the four truths it never saw; the figure-8 lap in 4-13 m/s, the
# figure-8 in a swinging wind and the ground landing, with the campaigns' sensor noise;
# RTI at 50 Hz. The full method's estimator reads the IMU (y = m a_IMU - f). Ratios are
# paired against ml-mpc on the same seed.
#
#     drake-mlmpc campaign examples/campaigns/evaluation-realistic.yaml
#     drake-mlmpc summary out/evaluation-realistic.csv --pivot rmse ratio
name: evaluation-realistic
output: out/evaluation-realistic.csv
configurations:
  - name: nominal
    configuration: nominal
    changes: {mpc: {position_weight: [2560.0, 2560.0, 2560.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}, tracking: {k_position: [36.0, 36.0, 36.0], k_velocity: [12.0, 12.0, 12.0]}}
  - name: nominal-pid
    configuration: nominal-pid
    changes: {mpc: {position_weight: [2560.0, 2560.0, 2560.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}, tracking: {k_position: [36.0, 36.0, 36.0], k_velocity: [12.0, 12.0, 12.0]}}
    params: {k_integral: [48.0, 48.0, 48.0]}
  - name: offset-free
    configuration: offset-free
    changes: {estimator: {imu_process_noise: 200.0}, mpc: {position_weight: [2560.0, 2560.0, 2560.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
  - name: ml-cbac
    configuration: ml-cbac
    changes: {estimator: {imu_process_noise: 50.0}, mpc: {position_weight: [2560.0, 2560.0, 2560.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
  - name: ml-cbac-diff
    configuration: ml-cbac-diff
    changes: {mpc: {position_weight: [2560.0, 2560.0, 2560.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
  - name: ml-mpc-paper
    configuration: ml-mpc-paper
    changes: {estimator: {imu_process_noise: 200.0}, mpc: {position_weight: [2560.0, 2560.0, 2560.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
  - name: ml-mpc
    configuration: ml-mpc
    changes: {estimator: {imu_process_noise: 50.0, rate_process_noise: 200.0, rate_time_constant: 0.25}, mpc: {position_weight: [2560.0, 2560.0, 2560.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
  - name: indi
    configuration: indi
    params: {k_d: 14.0, k_p: 49.0}
  - name: indi-mpc
    configuration: indi-mpc
    changes: {mpc: {position_weight: [2560.0, 2560.0, 2560.0], rate_weight: 0.05, velocity_weight: [1.0, 1.0, 1.0]}}
  - name: l1
    configuration: l1
    params: {cutoff: 0.7}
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
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
vehicle: realistic
