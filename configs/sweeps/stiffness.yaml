# Joint stiffness: tones.stiffness_scale multiplies every K_P and K_D the tones controller applies,
# so the optimiser works with softer or stiffer joints than its bounds alone allow (the paper: the
# untrained robot fell partly from "too much actuator stiffness"). Four scales x two seeds, one
# program (the scale is a number, not a shape).
base: ../quick.yaml
axes:
  tones.stiffness_scale: [0.5, 1.0, 2.0, 4.0]
  anneal.seed: [0, 1]
