# The spherical waypoint action (thesis section 5.2) trained by PPO alone: configs/offset_ppo.yaml's recipe at
# 13 M agent steps with `action: spherical` and the progress reward the action needs. No teacher.
# progress_per_m 50: cruising at ~1.5 m/s gains 0.015 m per simulation step, +0.75, more than the
# path-following term's best (+0.5 at d <= 0.1 m), so hovering on the path (which r_pf alone rewards) does not pay.
# Ablation row of RESULTS.md "Training recipes".
seed: 1
total_steps: 13_000_000   # agent steps (130 M simulation steps)
scenario: {train: 0.4, train_walls: 0.2, beginner: 0.15, intermediate: 0.1, proficient: 0.05, expert: 0.1}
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
