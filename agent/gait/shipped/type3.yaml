# The stub-trained gait of NAO type 3: the paper's GA (one run, the open-loop starter template on
# the stub with ODE's friction rows, contact_law=fds: the training defaults before contact_law=ode),
#   tfswalk train --robot-type 3 --stub-physics contact_law=fds --restarts 1 --out runs/type3
# (population 100, 28 generations, 77 s trials, seed 1; the final re-evaluation's pick of 10 candidates
# x 10 jittered starts). Genes (ch, ck, A, B, C, omega) = (7.78, -30.38, 10.44, -5.72, -28.51, 0.976);
# on that stub 0.510 m/s, 0/10 falls; on the real rcssserver3d 0.7.3 0.492 m/s, 0/10 falls
# (tfswalk evaluate GAIT --real-server --repeats 10 --seed 2). Summary: docs/robot-types/README.md
format: tfswalk-gait/1
name: ga-best-paper-seed1-gen28
robot_type: 3
params:
  ch_deg: 7.7831274233231795
  ck_deg: -30.375411199370877
  a_deg: 10.43549453079623
  b_deg: -5.7231090152190305
  c_deg: -28.5077385565074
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
