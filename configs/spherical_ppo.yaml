# Issue 12: the spherical waypoint action (quadjax.spherical, thesis 5.2) trained by PPO alone: configs/best.yaml
# (the PPO-only recipe; the planner's labels are offsets, so no distillation) at the goal's 13 M agent steps with
# the action and the progress reward it needs. progress_per_m 50: cruising at ~1.5 m/s gains 0.015 m per
# simulation step, +0.75, more than the path-following term's best (+0.5 at d <= 0.1 m), so hovering on the path
# (which r_pf alone rewards) does not pay.
seed: 1
total_steps: 13_000_000   # agent steps: the goal's budget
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
