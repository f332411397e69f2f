# The paper-001 move at a 20 m rope in gusty wind, then a 35 s hold at the target: the
# closed loop's load-positioning case. The sway sensor is a camera: 20 Hz, 50 ms latency,
# 1 mrad noise. `compare` runs the same cycle open loop (sway_control off).
name: paper-001-wind
description: Paper 001 move at 20 m in a steady 3 kN wind with 1.5 kN gusts, 35 s hold
duration: 70.0
control_rate: 100.0
drive_mode: speed
shaper: {kind: zvd}
planner: {profile: jerk_limited}
params:
  sim.wind_force: 3000.0
  sim.wind_gust_std: 1500.0
  sim.wind_gust_time_constant: 3.0
  sim.wind_seed: 7
  sim.sensor_rate: 20.0
  sim.sensor_latency: 0.05
  sim.sensor_angle_noise: 0.001
  sim.sensor_seed: 3
initial: {trolley_position: -15.0, rope_length: 20.0}
compare: {sway_control: "off"}
timeline:
  - {t: 0.5, phase: move, move_to: {trolley_position: 25.0}}
  - {t: 35.0, phase: hold, joystick: {trolley: 0.0}}
