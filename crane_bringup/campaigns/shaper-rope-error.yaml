# Every shaper against a wrong rope length in its model, on the nonlinear plant: the rope
# the controllers are told is the true one times (1 + sim.rope_length_bias), so each shaper
# is designed for the wrong frequency (true / design = sqrt(1 + bias)). Paper 000's force
# push, whose residual sway after the stop measures each shaper's insensitivity; the report
# plots it over the unshaped residual beside crane_shaper.sensitivity's theoretical curve.
scenario: paper-000
description: shapers over a rope error of -30 % .. +30 % (paper-000, force mode)
vary:
  - shaper.kind=none,zv,zvd,zvdd,ei
  - sim.rope_length_bias=-0.3:0.3:7
