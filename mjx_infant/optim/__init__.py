"""The optimiser: `objective` (U of eq. 18), `schedule` (the developmental stages), `anneal` (the
annealer: pure init/ask/tell), `develop` (the pure developmental programs), `programs` (those
programs jitted and sharded) and `shard` (the device mesh)."""
