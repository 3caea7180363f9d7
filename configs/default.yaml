# The body of Table 1 on the default floor. Every key is optional: omitted keys take the
# defaults documented in mjx_infant/model/body.py and mjx_infant/model/floor.py.
body:
  head_length: 0.16
  head_mass: 1.0
  torso_length: 0.35
  torso_mass: 6.2
  upper_body_fraction: 0.5
  upper_arm_length: 0.12
  upper_arm_mass: 0.19
  lower_arm_length: 0.14
  lower_arm_mass: 0.20
  thigh_length: 0.11
  thigh_mass: 0.41
  shank_length: 0.12
  shank_mass: 0.21
  foot_length: 0.06
  foot_mass: 0.12
floor:
  stiffness: 1.0e4   # K_E,floor [N/m] per contact point
  damping: 300.0     # K_V,floor [N s/m]
  friction: 0.9      # mu
  impedance: 0.5     # MuJoCo solimp d (see floor.py for what it trades)
sim:
  timestep: 0.002
  solver_iterations: 4
  ls_iterations: 4
  impl: auto         # c (MuJoCo C) without an accelerator, else jax (MJX); warp (pip install -e ".[warp]") runs MuJoCo Warp's kernels
