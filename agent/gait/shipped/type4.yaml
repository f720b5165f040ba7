# The stub-trained gait of NAO type 4: the paper's GA with the defaults on the calibrated stub,
#   tfswalk train --robot-type 4 --out runs/type4
# (population 100, 28 generations, 77 s trials, seed 1; the final re-evaluation's pick of 10 candidates
# x 10 jittered starts). Genes (ch, ck, A, B, C, omega) = (17.26, -36.06, 17.28, -7.14, -27.12, 0.702);
# on the stub 0.622 m/s, 0/10 falls. Summary: docs/robot-types/README.md
# (run with --workers 1, resumed with --workers 2 after 6 generations: the same trials bit for bit, as the stub's trials do not depend on the number of workers and a resumed run continues exactly)
format: tfswalk-gait/1
name: ga-best-paper-seed1-gen28
robot_type: 4
params:
  ch_deg: 17.257538106106914
  ck_deg: -36.061601166261816
  a_deg: 17.28069383210894
  b_deg: -7.1447403288425875
  c_deg: -27.116612503442564
  omega: 0.7018793162153452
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
