"""Design optimisation: objective (sign + penalty), candidate evaluation, cache, executors, DE runner,
checkpoints, history and progress. Nothing heavy is imported here; import the submodules you need."""
