# configs/spherical_wind.yaml in the pursuit waypoint action (`action: pursuit`, quadjax.env.actions.pursuit: the spherical
# waypoint with its angles measured from the line of sight to the path's lookahead point, so a zero action steers
# back onto the path); everything else, the teacher's labels included (the planner's plan as a pursuit action), the
# same. Ablation row of RESULTS.md "Path adherence": no closer to the path than the spherical action, and fewer
# successes on wall_gap; the policy's habitual side becomes a constant azimuth where nothing is in the way.
seed: 1
total_steps: 13_000_000   # agent steps (2x the thesis's 6.5 M; 130 M simulation steps)
scenario: {train: 0.2, train_walls: 0.13, train_cups: 0.08, train_deep_cups: 0.1, train_clutter: 0.1, train_clear_clutter: 0.07, train_chicane: 0.1, beginner: 0.05, intermediate: 0.08, proficient: 0.04, expert: 0.05}
env_overrides:
  action: pursuit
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
