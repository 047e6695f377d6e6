# Tiny run for tests and a quick end-to-end check: seconds of training, most of the time is compiling.
# Episodes are cut off after 300 simulation steps (30 agent steps) so that every update sees some end.
# The tests' learning check reuses this compiled program with another world (environment parameters are
# arguments of the program), hence the higher learning rate and no entropy bonus.
seed: 0
total_steps: 3072         # agent steps: 3 updates of 16 envs x 64 steps
scenario: intermediate
env_overrides: {max_sim_steps: 300}
num_envs: 16
num_steps: 64
num_epochs: 4
num_minibatches: 4
learning_rate: 1.0e-3
ent_coef: 0.0
checkpoint_every: 1
eval_every: 0
