# Issue 11, session 9: configs/dagger.yaml with one change, the teacher `deficit` (quadjax.planner.TEACHERS):
# the evaluation planner whose corridor minimises the sum over slices of the squared clearance deficit
# (3 m - C)^2 instead of maximising its bottleneck. The widest path gives room only at its tightest point:
# elsewhere any corridor whose clearance stays above that bottleneck ties, and the tie-break to the path makes
# it pass every other sphere at the bottleneck's clearance. A student imitating it to ~0.15 m (distillation
# MSE 0.02) has no margin there; the shipped student's forest APE is 0.38 m against the planner's 1.14 m.
# The deficit planner alone passes expert, dead-end, wall_gap and forest 50/50 each (S = 12345).
# Result (session 9, seed 1, S = 12345 / 31337, RESULTS.md): intermediate 95 / 100, proficient 96 / 99, expert
# 94 / 98, dead-end 0 / 0, wall_gap 71 / 70, forest 72 / 65, slalom 91 / 100 %: within dagger's spread. Not shipped.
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
bc_teacher: deficit       # the evaluation planner with the deficit objective (every sphere passed gets room)
bc_buffer: 32768          # labelled samples kept from earlier updates (64 updates of 512)
bc_buffer_batch: 512      # of them in every minibatch's distillation term
