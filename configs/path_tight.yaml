# configs/spherical_wind.yaml with a tighter needless-offset term: distance from the path is charged beyond 0.3 m (not 1 m),
# at 0.3 per metre (not 0.2), wherever the next 25 m of the path (the LiDAR's range, not 15 m) are clear of spheres.
# Ablation row of RESULTS.md "Training recipes" (training seed 1): closer to the path on every row, fewer successes in
# the wall_gap and forest families.
seed: 1
total_steps: 13_000_000   # agent steps (2x the thesis's 6.5 M; 130 M simulation steps)
scenario: {train: 0.2, train_walls: 0.13, train_cups: 0.08, train_deep_cups: 0.1, train_clutter: 0.1, train_clear_clutter: 0.07, train_chicane: 0.1, beginner: 0.05, intermediate: 0.08, proficient: 0.04, expert: 0.05}
env_overrides:
  action: spherical
  controller: dob
  reward: {r_collision: -10000, progress_per_m: 50.0, off_path_per_m: 0.3, off_path_free_m: 0.3, clear_lookahead_m: 25.0}
  perturb:
    wind_mps: [0.0, 7.0]             # mean wind speed [m/s], random horizontal direction, drawn per episode
    gust_mps: [0.0, 3.0]             # gusts (Ornstein-Uhlenbeck, tau 2 s): stationary sigma per axis [m/s]
    mass_scale: [0.7, 1.3]           # true / nominal, drawn per episode (the controller keeps the nominal model)
    inertia_scale: [0.7, 1.3]
    drag_scale: [0.7, 1.3]
    thrust_scale: [0.7, 1.3]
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
eval_every: 100
eval_episodes: 16
bc_coef: 2.0              # distillation weight at the start ...
bc_coef_final: 0.0        # ... annealed linearly to 0 ...
bc_anneal_fraction: 0.5   # ... over the first half of the run: PPO alone for the second
bc_labels: 512            # planner labels per update (of 16,384 samples), 2 envs per rollout step
bc_label_floor: 0.1       # envs are picked with probability ~ 0.1 + their max LiDAR closeness
bc_teacher: full          # the evaluation planner as the teacher
bc_buffer: 32768          # labelled samples kept from earlier updates (64 updates of 512)
bc_buffer_batch: 512      # of them in every minibatch's distillation term
