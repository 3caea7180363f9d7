"""The controller and one closed-loop episode: `cpg` (oscillators, eqs. 4-11), `ik`, `targets`
(joint targets from phases, eq. 12), `reflex` (the hand reflex; the PD tones are the engine's), `knobs` (the
controller's settings), `params` (the tuning parameters C, eq. 17) and `rollout`."""
