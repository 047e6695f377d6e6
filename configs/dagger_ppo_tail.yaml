# Issue 11, session 8: configs/dagger.yaml with the distillation weight annealed from 2.0 to 0 over the first
# 60 % of the updates (instead of to 0.5 over all of them), so that the last 3.6 M agent steps are PPO alone,
# starting from the distilled student. Why: both PPO-only policies (configs/best.yaml, 14 M steps, and
# configs/best_budget.yaml, 6.5 M) pass the dead-end in 100 % of the episodes (they climb over the shell,
# results/shipped_all.json, results/best_budget_all.json) while every distilled student scores 0 %: the
# planner's tight corridors are what the students copy, and PPO's own wider detours are what the dead end
# needs. One change against dagger.yaml (bc_coef_final 0.5 -> 0, bc_anneal_fraction 1.0 -> 0.6).
# Result (session 8, 1 training seed, S = 12345): expert 81, wall_gap 18, forest 89 %, dead-end 0 %; APE doubles.
# Not shipped.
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
bc_coef_final: 0.0        # ... annealed linearly to 0 over the first 60 % of the run; then PPO alone
bc_anneal_fraction: 0.6
bc_labels: 512            # planner labels per update (of 16,384 samples), 2 envs per rollout step
bc_label_floor: 0.1       # envs are picked with probability ~ 0.1 + their max LiDAR closeness
bc_teacher: full          # the evaluation planner as the teacher
bc_buffer: 32768          # labelled samples kept from earlier updates (64 updates of 512)
bc_buffer_batch: 512      # of them in every minibatch's distillation term
