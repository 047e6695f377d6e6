# What `python train.py` runs with no arguments: the recipe of the policy shipped in quadjax/policies/default
# (seed 2; RESULTS.md "The shipped default policy"; 7-8 min on 2 CPU cores).
#
# A fine-tune of `spherical_wind` (quadjax/policies/spherical_wind, configs/spherical_wind.yaml: the spherical
# waypoint action flown by the disturbance-observer controller, trained in wind and under model error) toward the
# path, from its weights and observation statistics (init_policy), PPO alone, 8 M agent steps at 0.3 x its
# learning rate, with
# - a strong needless-offset term: distance from the path beyond 0.3 m (not 1 m) charged at 1.0 per metre (not 0.2)
#   wherever the next 25 m of the path (the LiDAR's range, not 15 m) are clear of spheres;
# - five times the collision penalty (r_collision -50000): keeps the margin to walls that the closer flight takes;
# - LiDAR dropout drawn per episode (0-50 % of the rays return nothing);
# - large spheres beside a clear path (train_clear_large, 7 % of episodes, taken from `train`).
# The same wind and model error as spherical_wind's training in every episode.
seed: 2
total_steps: 8_000_000   # agent steps after the 13 M of configs/spherical_wind.yaml
scenario: {train: 0.13, train_walls: 0.13, train_cups: 0.08, train_deep_cups: 0.1, train_clutter: 0.1, train_clear_clutter: 0.07, train_clear_large: 0.07, train_chicane: 0.1, beginner: 0.05, intermediate: 0.08, proficient: 0.04, expert: 0.05}
env_overrides:
  action: spherical
  controller: dob
  reward: {r_collision: -50000, progress_per_m: 50.0, off_path_per_m: 1.0, off_path_free_m: 0.3, clear_lookahead_m: 25.0}
  perturb:
    wind_mps: [0.0, 7.0]             # mean wind speed [m/s], random horizontal direction, drawn per episode
    gust_mps: [0.0, 3.0]             # gusts (Ornstein-Uhlenbeck, tau 2 s): stationary sigma per axis [m/s]
    mass_scale: [0.7, 1.3]           # true / nominal, drawn per episode (the controller keeps the nominal model)
    inertia_scale: [0.7, 1.3]
    drag_scale: [0.7, 1.3]
    thrust_scale: [0.7, 1.3]
    lidar_dropout: [0.0, 0.5]        # probability that a ray returns nothing, drawn per episode
num_envs: 64
num_steps: 256
num_epochs: 4
num_minibatches: 8
learning_rate: 1.5e-4     # 0.3 x configs/spherical_wind.yaml's, annealed linearly to 0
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
eval_every: 100
eval_episodes: 16
bc_coef: 0.0
init_policy: spherical_wind   # quadjax/policies/spherical_wind; other seeds: --init-policy runs/<spherical_wind run>
