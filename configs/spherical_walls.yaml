# Issue 12/11, session 15: configs/spherical_ppo.yaml with one change: train_walls 0.35 (was 0.2), train 0.25
# (was 0.4). Two of its three seeds met the vertical column (a 70 m bar needing a sideways detour) head-on, 0 %;
# train_walls's rows at random angles up to 8 spheres are the training world closest to "the detour must be
# perpendicular to the obstacle": does more of it remove the vertical-detour habit?
seed: 1
total_steps: 13_000_000   # agent steps: the goal's budget
scenario: {train: 0.25, train_walls: 0.35, beginner: 0.15, intermediate: 0.1, proficient: 0.05, expert: 0.1}
env_overrides:
  action: spherical
  reward: {r_collision: -10000, progress_per_m: 50.0}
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
