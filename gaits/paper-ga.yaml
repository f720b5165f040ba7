format: tfswalk-gait/1
name: ga-best-paper-seed1-gen28
robot_type: 0
params:
  ch_deg: 9.064663473156585
  ck_deg: -30.375411199370877
  a_deg: 15.227811636374629
  b_deg: -7.677813203344314
  c_deg: -38.17245486667578
  omega: 0.9513061319561936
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
