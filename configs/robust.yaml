# Issue 13, session 7: domain randomisation. configs/dagger.yaml (the shipped recipe) trained in perturbed worlds:
# every training episode draws each perturbation uniformly from its range (quadjax.perturb), from off up to
# about the robustness suite's second level. Evaluation worlds stay nominal (evaluate.py builds its own envs);
# `evaluate.py --suite robustness` measures what it buys. One change against dagger.yaml: env_overrides.perturb.
seed: 1
total_steps: 9_000_000    # agent steps (90 M simulation steps; 30 min at ~5,100 agent steps/s)
scenario: {train: 0.3, train_walls: 0.15, train_cups: 0.08, train_deep_cups: 0.1, beginner: 0.12, intermediate: 0.1, proficient: 0.05, expert: 0.1}
env_overrides:
  reward: {r_collision: -10000}
  perturb:
    lidar_noise_m: [0.0, 0.5]        # Gaussian range noise sigma [m]
    lidar_dropout: [0.0, 0.3]        # probability a ray returns nothing
    lidar_false_return: [0.0, 0.02]  # probability of a spurious nearer hit
    wind_mps: [0.0, 2.0]             # mean wind, random horizontal direction [m/s]
    gust_mps: [0.0, 1.0]             # OU gusts, stationary sigma per axis [m/s]
    mass_scale: [0.85, 1.15]         # true model / the controller's nominal one
    inertia_scale: [0.85, 1.15]
    drag_scale: [0.85, 1.15]
    thrust_scale: [0.85, 1.15]
    sphere_cross_mps: [0.0, 1.0]     # spheres crossing the path, timed to meet the quadcopter [m/s]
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
bc_coef_final: 0.5        # ... annealed linearly to this over the run (PPO takes over, the teacher stays an anchor)
bc_anneal_fraction: 1.0
bc_labels: 512            # planner labels per update (of 16,384 samples), 2 envs per rollout step
bc_label_floor: 0.1       # envs are picked with probability ~ 0.1 + their max LiDAR closeness
bc_teacher: full          # the evaluation planner as the teacher
bc_buffer: 32768          # labelled samples kept from earlier updates (64 updates of 512)
bc_buffer_batch: 512      # of them in every minibatch's distillation term
