# The stub-trained gait of NAO type 3: the paper's GA with the defaults on the calibrated stub,
#   tfswalk train --robot-type 3 --out runs/type3
# (population 100, 28 generations, 77 s trials, seed 1; the final re-evaluation's pick of 10 candidates
# x 10 jittered starts). Genes (ch, ck, A, B, C, omega) = (19.89, -43.57, 17.83, -7.14, -24.40, 0.483);
# on the stub 0.623 m/s, 0/10 falls. Summary: docs/robot-types/README.md
# (run with --workers 1, the same trials bit for bit: the stub's trials do not depend on the number of workers)
format: tfswalk-gait/1
name: ga-best-paper-seed1-gen28
robot_type: 3
params:
  ch_deg: 19.8856070622287
  ck_deg: -43.56633938414153
  a_deg: 17.83152729976439
  b_deg: -7.1447403288425875
  c_deg: -24.39701792240553
  omega: 0.4831325148915614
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
