# Issue 11, session 5: configs/deep_full.yaml with the distillation weight held at 2.0 (no annealing to 0.5):
# the deep_full student (and every earlier one) underfits the teacher's large actions -- it never commands the
# action square's corner that deep cups and the dead-end need (2/16 deep-cup worlds, deepvis 0/16) -- and PPO's surrogate,
# which takes over as the weight anneals, is the suspect.
seed: 1
total_steps: 9_000_000    # agent steps (90 M simulation steps; 30 min at ~5,100 agent steps/s)
scenario: {train: 0.3, train_walls: 0.15, train_cups: 0.08, train_deep_cups: 0.1, beginner: 0.12, intermediate: 0.1, proficient: 0.05, expert: 0.1}
env_overrides:
  reward: {r_collision: -10000}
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
bc_coef_final: 2.0        # ... held (no annealing)
bc_anneal_fraction: 1.0
bc_labels: 512            # planner labels per update (of 16,384 samples), 2 envs per rollout step
bc_label_floor: 0.1       # envs are picked with probability ~ 0.1 + their max LiDAR closeness
bc_teacher: full          # the evaluation planner as the teacher
