# What `python train.py` runs with no arguments: a policy that clearly beats the controller alone (and the
# thesis's agent) in about 15 minutes on a 2-core CPU. Measured on the development machine (2 cores, shared
# with other jobs): 13,000 agent steps/s, 12 m 49 s of training + 35 s compiling + 25 s of evaluations; the
# deterministic policy then scored (evaluate.py, 32 episodes) success 100 / 97 / 72 / 44 % on
# beginner / intermediate / proficient / expert (thesis Table 4.2: 91 / 72 / 44 / 31 %). Learning starts
# late: the in-training evaluation shows ~0 % success until ~5 M agent steps.
#
# Thesis PPO hyperparameters (Table 3.3), but 64 environments with 256-step rollouts instead of 8 x 1024:
# the same kind of batch (16,384 vs 8,192 agent steps per update) at much higher throughput, because one
# compiled step serves 64 quadcopters. GAE bootstraps on time-limit truncation, so short rollouts are fine.
seed: 0
total_steps: 10_000_000   # agent steps (= 100 M simulation steps)
scenario: train           # the thesis's 6-obstacle training worlds
env_overrides: {}
num_envs: 64
num_steps: 256
num_epochs: 4
num_minibatches: 4
learning_rate: 2.5e-4
lr_schedule: constant
gamma: 0.99
gae_lambda: 0.95
clip_eps: 0.2
vf_coef: 0.5
ent_coef: 0.001
max_grad_norm: 0.5
obs_norm: nav
checkpoint_every: 50      # updates (about every 50 s)
eval_every: 50            # deterministic-policy evaluation in the training worlds
eval_episodes: 16
