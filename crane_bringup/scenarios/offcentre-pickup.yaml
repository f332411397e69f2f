# An off-centre pickup: the container comes off the ground 0.05 rad out of plumb under a
# 10 m rope, the crane at rest. The damping loop takes the sway out and brings the trolley
# back to where it stood. `compare` leaves the loop off.
name: offcentre-pickup
description: Off-centre pickup, 0.05 rad initial sway at 10 m, crane at rest
duration: 20.0
control_rate: 100.0
drive_mode: speed
shaper: {kind: zvd}
planner: {profile: jerk_limited}
params:
  sway_control.mode: damping
  sim.sensor_rate: 20.0
  sim.sensor_latency: 0.05
  sim.sensor_angle_noise: 0.001
  sim.sensor_seed: 3
initial: {trolley_position: 0.0, rope_length: 10.0, trolley_angle: 0.05}
compare: {sway_control: "off"}
timeline:
  - {t: 0.0, phase: settle, joystick: {trolley: 0.0}}
