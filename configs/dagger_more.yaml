# Issue 11, session 7: configs/dagger.yaml with four times the teacher labels (2,048 per update, 8 envs per
# rollout step) and a ring four times as large (131,072 samples: still the last 64 updates, about 1 M agent
# steps). Why: offline the held-out error falls 19-32 % per doubling of the labels (results/issue11/s6/
# bc_scaling.json), and labelling is cheap: `python -m quadjax.bench train --updates 3` gives 5,600 agent
# steps/s with 512 labels, 5,800 with 1,024 and 4,700 with 4,096 (session 7, 2-core CPU). One change against
# dagger.yaml: more DAgger data.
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
bc_coef_final: 0.5        # ... annealed linearly to this over the run (PPO takes over, the teacher stays an anchor)
bc_anneal_fraction: 1.0
bc_labels: 2048           # planner labels per update (of 16,384 samples), 8 envs per rollout step
bc_label_floor: 0.1       # envs are picked with probability ~ 0.1 + their max LiDAR closeness
bc_teacher: full          # the evaluation planner as the teacher
bc_buffer: 131072         # labelled samples kept from earlier updates (64 updates of 2,048)
bc_buffer_batch: 512      # of them in every minibatch's distillation term
