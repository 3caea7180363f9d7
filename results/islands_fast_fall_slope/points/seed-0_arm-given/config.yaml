body:
  head_length: 0.16
  head_mass: 1.0
  torso_length: 0.35
  torso_mass: 6.2
  upper_body_fraction: 0.5
  upper_arm_length: 0.12
  upper_arm_mass: 0.19
  lower_arm_length: 0.14
  lower_arm_mass: 0.2
  thigh_length: 0.11
  thigh_mass: 0.41
  shank_length: 0.12
  shank_mass: 0.21
  foot_length: 0.06
  foot_mass: 0.12
  shoulder_width: 0.16
  hip_width: 0.11
  torso_radius: 0.065
  arm_radius: 0.02
  leg_radius: 0.028
  foot_width: 0.04
  contact_radius: 0.02
  foot_contact_radius: 0.008
  joint_armature: 0.003
  joint_damping: 0.05
  torque_limits:
    neck: 4.0
    waist: 15.0
    shoulder: 8.0
    elbow: 5.0
    hip: 15.0
    knee: 8.0
    ankle: 3.0
posture:
  elbow_flexion: 0.15
  knee_flexion: 1.7
  foot_pitch_down: 0.3
floor:
  stiffness: 10000.0
  damping: 300.0
  friction: 0.9
  impedance: 0.5
sim:
  timestep: 0.002
  solver_iterations: 4
  ls_iterations: 4
  integrator: euler
  joint_limits: true
  impl: c
params:
  share_left_right: true
  kp_bounds:
  - 1.0
  - 80.0
  kd_bounds:
  - 0.02
  - 3.0
  kpb_bounds:
  - 1.0
  - 120.0
  kdb_bounds:
  - 0.02
  - 5.0
  gamma_bounds:
  - 0.0
  - 6.283185307179586
  twist_bounds:
  - 0.0
  - 0.5
cpg:
  period: 0.5
  swing_duration: 0.25
  arm_stride: 0.08
  leg_stride: 0.12
  arm_height: 0.04
  leg_height: 0.03
  leg_knee_flex: 0.4
  touchdown_debounce: 0.02
  min_swing_fraction: 0.5
  coupling: 10.0
  load_feedback: 0.0
reflex:
  enabled: true
  extensor: 1.5
  flexor: 1.0
  time_constant: 0.15
  crossed: false
tones:
  stiffness_scale: 1.0
episode:
  seconds: 5.0
  control_substeps: 5
  init_noise: 0.02
  fall_height: 0.1
  fall_roll: 1.0
  effort: abs_work
objective:
  w: 1.0
  tracking_ref: 1.885
  progress_ref: 0.2372
  power_ref: 109.1
  required_speed: 0.0
  eye_ref: 0.142
  fall_penalty: 5.0
  nonfinite_penalty: 50.0
  fall_slope: 1.0
schedule:
  order:
  - tones
  - primitive
  - efficient
  - bipedal
  stages:
    tones:
      iterations: 30
      alpha: 0.9
      eye: 0.0
      reflex: false
      groups:
      - gains:neck
      - gains:trunk
      - gains:hips
      - gains:arms
      - gains:legs
      sequential: true
      merge: false
      refine: 0.0
    primitive:
      iterations: 30
      alpha: 0.5
      eye: 0.0
      reflex: true
      groups:
      - gains:arms
      - gamma
      - twist
      sequential: false
      merge: false
      refine: 0.0
    efficient:
      iterations: 30
      alpha: 0.1
      eye: 0.0
      reflex: true
      groups:
      - gains:neck
      - gains:trunk
      - gains:hips
      - gains:arms
      - gains:legs
      - gamma
      - twist
      sequential: false
      merge: true
      refine: 0.0
    bipedal:
      iterations: 10
      alpha: 0.1
      eye: 1.0
      reflex: true
      groups:
      - gains:neck
      - gains:trunk
      - gains:hips
      - gains:arms
      - gains:legs
      - gamma
      - twist
      sequential: false
      merge: false
      refine: 0.0
  ramp: 5
anneal:
  population: 8
  mode: walkers
  seed: 0
  t0: 1.0
  stage_accept: 0.5
  stage_cooling: 0.1
  final_cooling: 0.0001
  ess: 0.9
  final_ess: 0.2
  cool_limit: 0.5
  sweeps: 1
  t_min: 1.0e-05
  sigma0: 0.08
  sigma_min: 0.002
  sigma_fall_min: 0.0002
  sigma_max: 0.15
  target_accept: 0.3
  max_fall: 0.3
  adapt_rate: 0.3
  phase_step: 0.5
  twist_step: 1.0
  jump: 0.05
  selection: 0.0
  restart_rate: 0.2
  ladder_ratio: 1.5
  rungs: 8
  noise: paired
  best_evals: 2
  crown_evals: 8
  initial: ''
  init_spread: 0.0
  random_start: []
  islands:
  - start
  - trot
  - ls_walk
  - ds_walk
  migration: 0.0
  untrained: given
  untrained_gains: 0.5
  untrained_fall_s: 2.0
run:
  chunk: 5
  checkpoint_every: 25
  keep_checkpoints: 3
  max_nonfinite_iterations: 3
  compile_cache: ~/.cache/mjx_infant/jax
analysis:
  seconds: 12.0
  transient: 2.0
  min_stance: 0.03
  min_swing: 0.03
  phase_tol: 0.1
  section_phase: 0.0
