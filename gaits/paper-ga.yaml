format: tfswalk-gait/1
name: ga-best-paper-seed1-gen21
params:
  ch_deg: 10.24259690117492
  ck_deg: -15.659351369200209
  a_deg: 14.819510956881016
  b_deg: -15.3380098689262
  c_deg: -18.974819073509835
  omega: 0.1915956222021769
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
