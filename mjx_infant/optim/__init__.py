"""The optimiser: `objective` (U of eq. 18), `schedule` (the developmental stages), `strategy` (the
interface every optimiser implements: pure init/ask/tell), `anneal` (the annealer's machinery) with
its modes `walkers`, `chains`, `tempering`, `es` (evosax's strategies), `modes` (anneal.mode ->
strategy), `racing` (the run's best), `development` (the pure developmental programs), `programs`
(those programs jitted and sharded) and `shard` (the device mesh)."""
