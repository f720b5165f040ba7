format: tfswalk-gait/1
name: paper-ga-20s-trials-seed1
params:
  ch_deg: 18.16799936726685
  ck_deg: -41.0714060912814
  a_deg: 17.83152729976439
  b_deg: -12.587156353059015
  c_deg: -33.9790067831529
  omega: 0.39312607930088816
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
