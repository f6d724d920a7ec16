# The thesis vehicle with every library effect switched off: the baseline model that the
# discrepancy workflow compares against (fwmav-swarm effects lists the library).
base: thesis_3g2
name: baseline
description: Thesis vehicle (Table 6.1) with every effect of the effect library off.
effects:
  winding_temp_coeff: {enabled: false}
  bushing_friction_heat: {enabled: false}
  speed_dependent_convection: {enabled: false}
