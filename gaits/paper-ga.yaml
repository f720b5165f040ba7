# The paper's GA (tfswalk train defaults: 28 x 100, 77 s trials, seed 1) on the stub calibrated
# against the real rcssserver3d 0.7.3 (one 20 ms step per cycle). Run: docs/paper-ga-calibrated/.
# On the stub: 0.498 m/s over 77 s, no fall in 10 jittered starts. On the real server: see README Results.
format: tfswalk-gait/1
name: paper-ga-calibrated-stub-seed1-gen28
params:
  ch_deg: 15.270087688110337
  ck_deg: -49.645408569841685
  a_deg: 13.28554150482131
  b_deg: -7.1447403288425875
  c_deg: -38.1466052936215
  omega: 0.9759581722381748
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
  heading_gain_per_deg: 0.0
  heading_integral_gain_per_deg_s: 0.0
  heading_max_fraction: 0.3
allow_out_of_bounds: false
