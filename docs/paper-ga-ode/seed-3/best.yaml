format: tfswalk-gait/1
name: ga-best-paper-seed3-gen21
robot_type: 0
params:
  ch_deg: 7.783709439124571
  ck_deg: -45.45736432478711
  a_deg: 35.5102067574039
  b_deg: -3.0841265366390473
  c_deg: -39.579711400813615
  omega: 0.7063665500257311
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
