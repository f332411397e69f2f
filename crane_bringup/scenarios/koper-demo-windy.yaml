# A ship-to-shore cycle on the Panamax crane of the Port of Koper (Raubar and Vrancic 2012,
# Table 1): hoist the container out of the ship, travel 48 m to the truck lane while
# lowering, set it down, and go back with the operator's joystick through the shaper.
# The windy variant: a steady 3 kN wind on the container with 1.5 kN gusts (3 s
# correlation), the sway seen by a camera (20 Hz, 50 ms latency, 1 mrad). `compare` runs the
# same cycle with the closed sway loop off (the open-loop shaper and planner only).
name: koper-demo-windy
description: Ship-to-shore cycle in gusty wind, closed loop against open loop
duration: 110.0
control_rate: 100.0
drive_mode: speed
shaper: {kind: zvd}
planner: {profile: jerk_limited}
initial: {trolley_position: 33.0, rope_length: 25.0}
params:
  sim.wind_force: 3000.0
  sim.wind_gust_std: 1500.0
  sim.wind_gust_time_constant: 3.0
  sim.wind_seed: 11
  sim.sensor_rate: 20.0
  sim.sensor_latency: 0.05
  sim.sensor_angle_noise: 0.001
  sim.sensor_seed: 5
compare: {sway_control: "off"}
timeline:
  # The operator hoists the container out of the hold: 1 m/s up for 12 s (25 m -> 13 m).
  - {t: 0.0, phase: hoist-from-ship, joystick: {hoist: -0.5}}
  - {t: 12.0, joystick: {hoist: 0.0}}
  # Automatic move to the truck lane, lowering to 20 m during the travel.
  - {t: 14.0, phase: travel-to-truck, move_to: {trolley_position: -15.0, rope_length: 20.0}}
  # The operator sets the container down on the truck: 1 m/s down for 3 s.
  - {t: 58.0, phase: lower-to-truck, joystick: {hoist: 0.5}}
  - {t: 61.0, joystick: {hoist: 0.0}}
  # Back to the ship by joystick, hoisting the empty spreader up at the same time.
  - {t: 64.0, phase: return-by-joystick, joystick: {trolley: 1.0, hoist: -0.5}}
  - {t: 72.0, joystick: {trolley: 1.0, hoist: 0.0}}
  - {t: 84.0, joystick: {trolley: 0.0}}
