# The recipe of the policy shipped as `spherical_wind` (quadjax/policies/spherical_wind, training seed 2; the default
# before the current one, and the start of its fine-tune, configs/default.yaml; RESULTS.md "The shipped
# `spherical_wind` policy"). About 20 min on 2 CPU cores.
#
# configs/spherical_dagger.yaml (the spherical waypoint action, PPO plus distillation from the privileged planner
# annealed from 2 to 0 over the first half of the run; quadjax/policies/spherical) with three changes for flight in
# wind and close to the path:
# - the disturbance-observer controller (`controller: dob`), which holds the waypoint in wind and under model error;
# - every episode in wind (mean 0-7 m/s, random horizontal direction, gusts 0-3 m/s) with mass, inertia, drag and
#   thrust each within +-30 % of nominal; the controller keeps the nominal model;
# - the needless-offset reward (off_path_per_m: distance from the path beyond 1 m is charged where the path ahead
#   is clear of spheres) and two training worlds that need it: clutter around a clear path and chicanes.
# 13 M agent steps (130 M simulation steps, 2x the thesis's 65 M).
seed: 2
total_steps: 13_000_000   # agent steps (2x the thesis's 6.5 M; 130 M simulation steps)
scenario: {train: 0.2, train_walls: 0.13, train_cups: 0.08, train_deep_cups: 0.1, train_clutter: 0.1, train_clear_clutter: 0.07, train_chicane: 0.1, beginner: 0.05, intermediate: 0.08, proficient: 0.04, expert: 0.05}
env_overrides:
  action: spherical
  controller: dob
  reward: {r_collision: -10000, progress_per_m: 50.0, off_path_per_m: 0.2}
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
