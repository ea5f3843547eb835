"""Training loops (Double DQN now; the diffusion trainer later) and run-folder checkpoints."""
