format: tfswalk-gait/1
name: ga-best-paper-seed1-gen19-2ms-model
params:
  ch_deg: 23.048933870846604
  ck_deg: -42.168201900995264
  a_deg: 17.28069383210894
  b_deg: -2.3847224068939425
  c_deg: -25.12581720519576
  omega: 0.6057179359916799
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
allow_out_of_bounds: false
