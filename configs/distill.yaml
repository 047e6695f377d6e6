# quadjax's distilled agent (issue 11): configs/best.yaml's PPO recipe plus a behaviour-cloning term towards
# the privileged planner (quadjax/planner.py, TEACHER preset) at states the policy itself visits (DAgger
# labelling inside the PPO program; see quadjax.ppo.distillation_loss). The actor still sees only the LiDAR
# image and the navigation vector; the planner only supplies labels during training. It trained the shipped policy
# (bc_teacher: local, that run's teacher).
seed: 1
total_steps: 12_000_000   # agent steps (120 M simulation steps, within 2x the thesis budget)
scenario: {train: 0.4, train_walls: 0.2, beginner: 0.15, intermediate: 0.1, proficient: 0.05, expert: 0.1}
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
bc_coef_final: 0.5        # ... annealed linearly to this over the run (PPO takes over, the teacher stays an anchor)
bc_anneal_fraction: 1.0
bc_labels: 1024           # planner labels per update (of 16,384 samples), 4 envs per rollout step
bc_label_floor: 0.1       # envs are picked with probability ~ 0.1 + their max LiDAR closeness
bc_teacher: local         # the teacher of the shipped run (quadjax.planner.TEACHERS)
