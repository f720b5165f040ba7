# The stub-trained gait of NAO type 4: the paper's GA (one run, the open-loop starter template on
# the stub with ODE's friction rows, contact_law=fds: the training defaults before contact_law=ode),
#   tfswalk train --robot-type 4 --stub-physics contact_law=fds --restarts 1 --out runs/type4
# (population 100, 28 generations, 77 s trials, seed 1; the final re-evaluation's pick of 10 candidates
# x 10 jittered starts). Genes (ch, ck, A, B, C, omega) = (1.09, -28.00, 17.28, -6.89, -36.40, 0.999);
# on that stub 0.581 m/s, 0/10 falls; on the real rcssserver3d 0.7.3 0.553 m/s, 0/10 falls
# (tfswalk evaluate GAIT --real-server --repeats 10 --seed 2). Summary: docs/robot-types/README.md
format: tfswalk-gait/1
name: ga-best-paper-seed1-gen28
robot_type: 4
params:
  ch_deg: 1.0853333948795996
  ck_deg: -28.00317602819971
  a_deg: 17.28069383210894
  b_deg: -6.885073321482167
  c_deg: -36.403249334505134
  omega: 0.9986331789255857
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
