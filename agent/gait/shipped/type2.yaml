# The stub-trained gait of NAO type 2: the paper's GA (one run, the open-loop starter template on
# the stub with ODE's friction rows, contact_law=fds: the training defaults before contact_law=ode),
#   tfswalk train --robot-type 2 --stub-physics contact_law=fds --restarts 1 --out runs/type2
# (population 100, 28 generations, 77 s trials, seed 1; the final re-evaluation's pick of 10 candidates
# x 10 jittered starts). Genes (ch, ck, A, B, C, omega) = (7.38, -30.38, 18.36, -7.14, -33.98, 0.976);
# on that stub 0.590 m/s, 0/10 falls; on the real rcssserver3d 0.7.3 0.520 m/s, 0/10 falls
# (tfswalk evaluate GAIT --real-server --repeats 10 --seed 2). Summary: docs/robot-types/README.md
format: tfswalk-gait/1
name: ga-best-paper-seed1-gen25
robot_type: 2
params:
  ch_deg: 7.375915488981217
  ck_deg: -30.375411199370877
  a_deg: 18.364204914767406
  b_deg: -7.1447403288425875
  c_deg: -33.9790067831529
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
