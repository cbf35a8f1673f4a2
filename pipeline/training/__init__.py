"""Training the networks: the loop, the jobs the stages run, checkpoints and model cards."""
