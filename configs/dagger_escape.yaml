# Issue 11, session 9: configs/dagger.yaml with one change, the teacher `escape` (quadjax.planner.TEACHERS):
# where the evaluation planner's corridor is blocked -- a state only a student reaches, e.g. the dead-end's
# shell 8 m ahead with the quadcopter still near the axis -- the plain widest path ties everywhere (every
# corridor cuts as deep into some sphere) and the trace falls back to the path: the DAgger label there is
# "fly straight in" (measured on the shipped student's dead-end episode: labels (0, 0) from x = 37.6 m to 42 m,
# 2-3 m off the axis). The escape teacher replans those states with a corridor that may move 2 m sideways per
# 1 m slice and labels the corner (-0.9, -1.0) there; wherever a free corridor exists its label is unchanged.
# Result (session 9, seed 1, S = 12345 / 31337, RESULTS.md): intermediate 98 / 99, proficient 98 / 97, expert
# 93 / 96, dead-end 0 / 0, wall_gap 74 / 69, forest 65 / 75, slalom 99 / 97 %: within dagger's spread. Not shipped.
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
bc_teacher: escape        # the evaluation planner, replanned steeper (2 cells per slice) where its corridor is blocked
bc_buffer: 32768          # labelled samples kept from earlier updates (64 updates of 512)
bc_buffer_batch: 512      # of them in every minibatch's distillation term
