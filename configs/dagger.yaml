# Issue 11, session 6: configs/deep_full.yaml plus DAgger's aggregated dataset (`bc_buffer`): the labelled samples
# of the last 64 updates (32,768 samples, about 1 M agent steps) stay in a ring in the runner state, and every
# minibatch's distillation term adds 512 of them to this update's ~64 labelled samples. Why: offline, the thesis
# network's error on held-out episodes falls steeply with the number of labels (scripts/bc_capacity.py, 9 k /
# 19 k / 38 k labels -> validation MSE 0.047 / 0.032 / 0.026; results/issue11/s6/bc_scaling.json) while it fits
# its training labels to 0.001-0.004: the students are short of labelled data, not of capacity, and the
# training runs' distillation loss stalls at 0.024. Teacher labels depend on the state only, so earlier
# rollouts' labels stay valid (Ross et al. 2011 aggregate all of them). One change against deep_full.yaml.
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
bc_labels: 512            # planner labels per update (of 16,384 samples), 2 envs per rollout step
bc_label_floor: 0.1       # envs are picked with probability ~ 0.1 + their max LiDAR closeness
bc_teacher: full          # the evaluation planner as the teacher
bc_buffer: 32768          # labelled samples kept from earlier updates (64 updates of 512)
bc_buffer_batch: 512      # of them in every minibatch's distillation term
