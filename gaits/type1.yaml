# The stub-trained gait of NAO type 1: the paper's GA with the defaults on the calibrated stub,
#   tfswalk train --robot-type 1 --out runs/type1
# (population 100, 28 generations, 77 s trials, seed 1; the final re-evaluation's pick of 10 candidates
# x 10 jittered starts). Genes (ch, ck, A, B, C, omega) = (17.26, -30.38, 10.44, -7.14, -27.67, 0.761);
# on the stub 0.564 m/s, 0/10 falls. Summary: docs/robot-types/README.md
format: tfswalk-gait/1
name: ga-best-paper-seed1-gen22
robot_type: 1
params:
  ch_deg: 17.257538106106914
  ck_deg: -30.375411199370877
  a_deg: 10.43549453079623
  b_deg: -7.1447403288425875
  c_deg: -27.667241978576776
  omega: 0.7605713689876009
time_base:
  omega_unit: rad_per_cycle
  cycle_s: 0.02
posture:
  raj1: -90.0
  laj1: -90.0
stand_pose:
  hip_pitch_deg: 10.0
  knee_deg: -20.0
ramp_s: 1.0
pd:
  kp_per_s: 20.0
  kd: 0.0
  groups: {}
  lead_cycles: 2.0
  target_margin_deg: 1.0
extras:
  arm_swing_gain: 0.0
  torso_lean_deg: 0.0
  heading_gain_per_deg: 0.01
  heading_integral_gain_per_deg_s: 0.002
  heading_max_fraction: 0.3
allow_out_of_bounds: false
