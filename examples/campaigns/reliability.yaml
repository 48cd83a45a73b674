# The README's reliability report: 100 runs each of the full method on the figure-8 and on
# the obstacle course, each with its own random wind (0-12 m/s, random horizontal
# direction) and sensor noise, re-planning with RTI at 50 Hz.
#
#     drake-mlmpc campaign examples/campaigns/reliability.yaml
name: reliability
output: out/reliability.csv
configurations: [ml-mpc]
backend: rti
seeds: 100
scenarios:
  - {preset: figure8, name: figure8}
  - {preset: obstacles, name: obstacles}
winds:
  - {speed: [0.0, 12.0], direction: random}
# Measurement noise of a motion-capture-grade state estimate.
noise: {position_noise: 0.005, velocity_noise: 0.02, attitude_noise: 0.003, rate_noise: 0.02}
# The vehicle model its recorded numbers were measured on (version 0.9's; the realistic
# vehicle, the default since 0.10, is flown in examples/campaigns/vehicle-realistic.yaml).
vehicle: ideal
