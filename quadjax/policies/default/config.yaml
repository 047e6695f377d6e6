seed: 2
total_steps: 8000000
scenario: {train: 0.13, train_walls: 0.13, train_cups: 0.08, train_deep_cups: 0.1,
  train_clutter: 0.1, train_clear_clutter: 0.07, train_clear_large: 0.07, train_chicane: 0.1,
  beginner: 0.05, intermediate: 0.08, proficient: 0.04, expert: 0.05}
env_overrides:
  action: spherical
  controller: dob
  reward: {r_collision: -50000.0, progress_per_m: 50.0, off_path_per_m: 1.0, off_path_free_m: 0.3,
    clear_lookahead_m: 25.0}
  perturb:
    wind_mps: [0.0, 7.0]
    gust_mps: [0.0, 3.0]
    mass_scale: [0.7, 1.3]
    inertia_scale: [0.7, 1.3]
    drag_scale: [0.7, 1.3]
    thrust_scale: [0.7, 1.3]
    lidar_dropout: [0.0, 0.5]
num_envs: 64
swarm: {}
num_steps: 256
num_epochs: 4
num_minibatches: 8
learning_rate: 0.00015
lr_schedule: linear
adam_eps: 1.0e-05
gamma: 0.995
gae_lambda: 0.95
clip_eps: 0.2
clip_value_loss: false
value_clip_eps: 0.2
vf_coef: 0.5
ent_coef: 0.001
max_grad_norm: 0.5
normalize_advantages: true
reward_scale: 0.01
bc_coef: 0.0
bc_coef_final: 0.0
bc_anneal_fraction: 1.0
bc_labels: 2048
bc_label_floor: 0.1
bc_buffer: 0
bc_buffer_batch: 256
bc_hard_weight: 0.0
bc_teacher: local
bc_candidates: false
obs_norm: nav
obs_clip: 10.0
encoder: cnn
encoder_options: {}
conv_features: [1]
conv_kernel: 5
conv_stride: 2
wrap_elevation: true
encoder_features: 32
share_encoder: false
actor_hidden: [128, 64, 32]
critic_hidden: [128, 64, 32]
activation: tanh
log_std_init: -0.5
init_policy: spherical_wind
updates_per_chunk: 1
checkpoint_every: 50
eval_every: 100
eval_episodes: 16
