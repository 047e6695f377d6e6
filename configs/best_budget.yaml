# configs/best.yaml within the thesis's budget (65 M simulation steps); see RESULTS.md.
# The thesis network layout (conv 5x5 circular + Linear(64->32), tanh MLPs [128, 64, 32]) but with separate
# LiDAR encoders for actor and critic (36,505 parameters); same reward *structure*; changes versus
# configs/thesis.yaml, each with the measurement that
# justified it, are listed in RESULTS.md:
#   - collision penalty r_collision -10,000 per simulation step (the agent sees -1,000 instead of -100):
#     under the thesis's -1,000 a 10 m detour costs about as much path-following reward as the crash
#     it avoids, and PPO settled on "stay on the path" (runs A-C: 0-12 % success after 5 M steps);
#   - gamma 0.995: a detour starts ~15 s (150 agent steps) before the obstacle, beyond gamma = 0.99's horizon;
#   - rewards x 0.01 and separate actor/critic encoders: with returns in the hundreds the value loss
#     dominated the clipped shared gradient and the policy never moved (approx. KL ~ 0, run A);
#   - a training mixture with obstacle-free worlds (beginner) and random sphere walls (train_walls);
#   - 64 envs x 256 steps, 8 minibatches, lr 5e-4 annealed linearly, initial action std 0.6.
seed: 1
total_steps: 6_500_000    # agent steps = 65 M simulation steps, the thesis budget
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
