"""The controller and one closed-loop episode: `cpg` (oscillators, eqs. 4-11), `ik`, `targets`
(joint targets from phases, eq. 12), `tones` (PD, eqs. 14-15, and the hand reflex), `knobs` (the
controller's settings), `params` (the tuning parameters C, eq. 17) and `rollout`."""
