# The obstacle course in a gust from 2 to 12 m/s, with sensor noise and a planner that
# needs 0.1 s per solve (longer than its 0.02 s RTI period):
#
#     drake-mlmpc run obstacles --scenario examples/scenarios/gusty_obstacles.yaml --config ml-mpc
preset: obstacles
name: gusty_obstacles
wind: {kind: gust, speed: 12.0, speed_before: 2.0, start_time: 2.0, duration: 4.0}
mpc: {backend: rti, period: 0.02}
faults:
  position_noise: 0.005
  velocity_noise: 0.02
  attitude_noise: 0.003
  rate_noise: 0.02
  seed: 1
  planner_delay: 0.1
