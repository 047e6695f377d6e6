# PPO alone in the thesis's waypoint-offset action: the thesis's network and reward structure with the changes
# that make PPO learn here (RESULTS.md "Settings that differ from the thesis"):
#   - collision penalty r_collision -10,000 per simulation step (the agent sees -1,000 instead of -100): under
#     the thesis's -1,000 a 10 m detour costs about as much path-following reward as the crash it avoids;
#   - gamma 0.995: a detour starts ~15 s (150 agent steps) before the obstacle, beyond gamma = 0.99's horizon;
#   - rewards x 0.01 and separate actor/critic encoders (36,505 parameters): with returns in the hundreds the
#     value loss dominated the clipped shared gradient and the policy did not move;
#   - a training mixture with obstacle-free worlds (beginner) and random sphere walls (train_walls);
#   - 64 envs x 256 steps, 8 minibatches, lr 5e-4 annealed linearly, initial action std 0.6.
# Ablation row of RESULTS.md "Training recipes" (the PPO-only baseline).
seed: 1
total_steps: 14_000_000   # agent steps (140 M simulation steps)
scenario: {train: 0.4, train_walls: 0.2, beginner: 0.15, intermediate: 0.1, proficient: 0.05, expert: 0.1}
env_overrides:
  reward: {r_collision: -10000}
num_envs: 64
num_steps: 256
num_epochs: 4
num_minibatches: 8
learning_rate: 5.0e-4
lr_schedule: linear
gamma: 0.995
gae_lambda: 0.95
clip_eps: 0.2
vf_coef: 0.5
ent_coef: 0.001
max_grad_norm: 0.5
reward_scale: 0.01
obs_norm: nav
share_encoder: false
log_std_init: -0.5
checkpoint_every: 50
eval_every: 50
eval_episodes: 16
