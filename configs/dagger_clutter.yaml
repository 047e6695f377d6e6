# Issue 11, session 8: configs/dagger.yaml plus a new training world kind, `train_clutter` (scenarios.CLUTTER:
# 10 small spheres, r 0.6-2.5 m, clustered over 30 m of the path within 11 m of it, at least 3 m apart surface
# to surface, beside the 6 random spheres of a thesis training world, here also r 0.6-2.5 m). Why: the
# LiDAR-limited planner (`--policy planner-visible`, session 5) passes wall_gap, forest and slalom 30/30 from
# the current scan alone, so a single scan holds what those worlds need; but no training world has ever shown
# the student more than 6 small spheres (the thesis's training spheres are r 4-10 m), and the forest is where
# it is weakest. Same obstacle capacity (16 slots), so no speed cost. One change against dagger.yaml: the
# mixture gives train_clutter 0.12, taken from train (0.30 -> 0.24) and beginner (0.12 -> 0.06).
# Result (session 8, 2 training x 2 evaluation seeds, RESULTS.md): forest 77.0, wall_gap 72.8, proficient 95.2 %
# (dagger: 72.7 / 67.8 / 98.0 %); dead-end 0 %. Session 9 added seed 3: over 3 seeds novel worlds 82.7 +- 1.4 %,
# intermediate-expert 96.2 +- 0.3 % (dagger: 79.6 +- 3.3 / 97.5 +- 0.9 %). Shipped from session 9 (seed 2).
seed: 1
total_steps: 9_000_000    # agent steps (90 M simulation steps; 30 min at ~5,100 agent steps/s)
scenario: {train: 0.24, train_walls: 0.15, train_cups: 0.08, train_deep_cups: 0.1, train_clutter: 0.12, beginner: 0.06, intermediate: 0.1, proficient: 0.05, expert: 0.1}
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
