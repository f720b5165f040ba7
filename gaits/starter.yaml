# tfswalk starter gait (see docs/tfs-gait.md for every key). Picked by hand from a small random
# search on the MuJoCo stub (NaoWorld, 5 ms substeps, one-cycle delay emulated) for robustness:
# about 5.6 m in 20 s (0.28 m/s) without falling from five starts jittered by 5 mm.
format: tfswalk-gait/1
name: starter
params:            # the six TFS genes, paper order (ch, ck, A, B, C, omega)
  ch_deg: 20.0     # hip offset, deg (+ = thigh forward)
  ck_deg: -38.0    # knee offset, deg (flexion negative)
  a_deg: 13.0      # hip amplitude of the forward portion, deg (>= 0)
  b_deg: -9.0      # hip amplitude of the backward portion, deg (<= 0)
  c_deg: -18.0     # knee flexion of the swing half, deg (<= 0)
  omega: 0.28      # rad per cycle (time_base below)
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
extras:            # off by default
  arm_swing_gain: 0.0
  torso_lean_deg: 0.0
allow_out_of_bounds: false
