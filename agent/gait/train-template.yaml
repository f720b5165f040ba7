# The starter gait (posture, PD gains, ramp; see starter.yaml) with the gyro heading hold on (extras,
# docs/tfs-gait.md): the heading-hold controller of the instrument, and `tfswalk train --template
# agent/gait/train-template.yaml`. It was the training default until 2026-12-24; the default is now the
# open-loop starter on a stub with ODE's friction rows (docs/training.md: a quick shuffle's stride
# asymmetry does not steer the real robot, so the hold misled the GA).
format: tfswalk-gait/1
name: train-template
params:            # the six TFS genes, paper order (ch, ck, A, B, C, omega)
  ch_deg: 18.0     # hip offset, deg (+ = thigh forward)
  ck_deg: -43.5    # knee offset, deg (flexion negative)
  a_deg: 13.3      # hip amplitude of the forward portion, deg (>= 0)
  b_deg: -10.4     # hip amplitude of the backward portion, deg (<= 0)
  c_deg: -19.0     # knee flexion of the swing half, deg (<= 0)
  omega: 0.48      # rad per cycle (time_base below)
time_base:
  omega_unit: rad_per_cycle
  cycle_s: 0.02
posture:           # joints the gait does not drive, deg; unlisted joints hold 0
  raj1: -90.0
  laj1: -90.0
stand_pose:        # sagittal pose before PlayOn (ankle keeps the foot flat)
  hip_pitch_deg: 10.0
  knee_deg: -20.0
ramp_s: 1.0        # amplitudes and offsets ramp in over this time after PlayOn
pd:
  kp_per_s: 20.0   # v [rad/s] = kp * (target - predicted angle) [rad] + kd * rate error
  kd: 0.0
  groups: {}
  lead_cycles: 2.0
  target_margin_deg: 1.0
extras:
  arm_swing_gain: 0.0
  torso_lean_deg: 0.0
  heading_gain_per_deg: 0.01            # stride asymmetry per deg of heading change since PlayOn
  heading_integral_gain_per_deg_s: 0.002  # ... per deg*s of its time integral
  heading_max_fraction: 0.3
allow_out_of_bounds: false
