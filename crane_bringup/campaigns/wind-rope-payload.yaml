# The closed loop against the open loop over the wind, the rope and the payload: the
# paper-001 move and 10 s of the hold after it, in a steady 3 kN wind with gusts of the
# varied strength. Does the loop ever make it worse? Heat maps of the residual sway per pair.
scenario: paper-001-wind
description: open vs closed loop over gusts x rope x payload (paper-001-wind, 45 s)
vary:
  - duration=45
  - sway_control.mode=off,positioning
  - sim.wind_gust_std=500,1500
  - initial.rope_length=10,20
  - crane.payload_mass=10000,40000
