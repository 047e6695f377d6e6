# The thesis's training run (Carlsen 2023, section 3.4, Table 3.3; ERRATA "Training budget").
#
# Budget: the thesis trained 65,000,000 *simulation* steps, i.e. 6,500,000 agent steps (one action every
# 10 simulation steps); quadjax budgets count agent steps. With 8 envs x 1024 steps that is 793 updates.
# Settings the thesis does not state are Stable-Baselines3's PPO defaults (what the original used):
# constant learning rate, Adam eps 1e-5, gradient clipping 0.5, no value clipping, advantage normalisation,
# log-std initialised to 0, orthogonal initialisation. Observation normalisation of the navigation values
# is quadjax's addition (obs_norm: none reproduces the original more closely).
seed: 0
total_steps: 6_500_000    # T_tot: 65 M simulation steps = 6.5 M agent steps
scenario: train           # 6 obstacles: one at the path midpoint, five between L/6 and 5L/6 (thesis 3.4)
env_overrides: {}         # t_max = 60,000 simulation steps is the environment default
num_envs: 8               # N_A
num_steps: 1024           # T
num_epochs: 4             # K (ERRATA)
num_minibatches: 4        # N_MB
learning_rate: 2.5e-4     # mu
lr_schedule: constant
adam_eps: 1.0e-5
gamma: 0.99               # gamma
gae_lambda: 0.95          # lambda_PPO
clip_eps: 0.2             # epsilon
clip_value_loss: false
vf_coef: 0.5              # c_vf
ent_coef: 0.001           # c_ent
max_grad_norm: 0.5
normalize_advantages: true
obs_norm: nav
# network (thesis 3.3.3, Table 3.5, ERRATA): 34,399 parameters
conv_features: [1]
conv_kernel: 5
conv_stride: 2
wrap_elevation: true
encoder_features: 32
share_encoder: true
actor_hidden: [128, 64, 32]
critic_hidden: [128, 64, 32]
activation: tanh
log_std_init: 0.0
checkpoint_every: 20
eval_every: 50
eval_episodes: 16
