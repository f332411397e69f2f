# Manual mode: the operator drives the trolley at full speed under a 10 m rope and lets go
# of the joystick; the (ZV) shaper is deliberately tuned for a rope 20 % too long (its frequency
# sqrt(g / 12 m)), so its stop leaves sway. The damping loop takes it out and brings the
# trolley back to where the reference stopped. `compare` leaves the loop off.
name: manual-stop
description: Full-speed joystick stop at 10 m with a mistuned shaper, damping loop
duration: 40.0
control_rate: 100.0
drive_mode: speed
shaper: {kind: zv}
planner: {profile: jerk_limited}
params:
  sway_control.mode: damping
  shaper.frequency_override: 0.9042
  sim.sensor_rate: 20.0
  sim.sensor_latency: 0.05
  sim.sensor_angle_noise: 0.001
  sim.sensor_seed: 3
initial: {trolley_position: -15.0, rope_length: 10.0}
compare: {sway_control: "off"}
timeline:
  - {t: 0.0, phase: drive, joystick: {trolley: 1.0}}
  - {t: 15.0, phase: stop, joystick: {trolley: 0.0}}
