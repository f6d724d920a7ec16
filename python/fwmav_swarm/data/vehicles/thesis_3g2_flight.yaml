# Repaired flight configuration of the thesis vehicle (issue 13), from `fwmav-swarm diagnose thesis`
# (docs/real-vehicle.md: every figure, baseline vs repaired, fit or held out, what stays unexplained).
# Only the named change differs from thesis_3g2. The payload stays 0: the candidate "five markers +
# tether as printed in sec. 6.3" did not clear the evidence margin once the lift factor was named (with
# it the hover current and 80 degC time overshoot); see docs/real-vehicle.md, "What stays unexplained".
# Written by fwmav-swarm diagnose thesis (issue 13); method: docs/real-vehicle.md.
# effects.twist_lift_factor: lift_factor fwmav-swarm diagnose thesis, round 1: fitted to hover_current, hover_case_80c_time, t46_rigid_lift_processed, t46_rigid_lift_raw, peak_lift_to_weight = 0.5829 - [0.5603, 0.6055] (95 % parametric bootstrap); evidence 1001.0, held-out chi^2 145101.8 -> 2208.4; other parameters typical
base: thesis_3g2
name: thesis-3.2g-23Hz-flight
description: "The Table 6.1 vehicle with what fwmav-swarm diagnose thesis named from the thesis's summary figures - the wing lifts 0.58 of the quasi-steady model's lift at the same kinematics, drag unchanged (docs/real-vehicle.md)"
effects:
  twist_lift_factor:
    enabled: true
    params:
    - 0.583
    - 1.0
