# The stub-trained gait of NAO type 0: the defaults of tfswalk train (three runs of the paper's GA,
# seeds 1-3, on the stub with ODE's contact law, contact_law=ode, the open-loop starter template),
#   tfswalk train --out runs/paper
# (each run population 100, 28 generations, 77 s trials, its final re-evaluation's pick of 10 candidates
# x 10 jittered starts; kept: seed 2, the best final fitness). Genes (ch, ck, A, B, C, omega) =
# (6.36, -43.96, 33.89, -6.70, -39.55, 0.791), a deep-crouch quick shuffle; on that stub 0.757 m/s,
# 0/10 falls; on the real rcssserver3d 0.7.3 0.708 m/s, 0/10 falls
# (tfswalk evaluate GAIT --real-server --repeats 10 --seed 2). The run: docs/paper-ga-ode/
format: tfswalk-gait/1
name: ga-best-paper-seed2-gen28
robot_type: 0
params:
  ch_deg: 6.3649319212567725
  ck_deg: -43.961102493243224
  a_deg: 33.88757685646919
  b_deg: -6.70305578040378
  c_deg: -39.5548492561855
  omega: 0.7911151390904338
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
