# The recipe of the policy shipped in quadjax/policies/spherical (`--policy spherical`, training seed 1; the
# default before configs/spherical_wind.yaml added the wind controller, wind and the needless-offset reward; RESULTS.md
# "The shipped spherical policy"). The thesis's controller flies it.
#
# The spherical waypoint action (thesis section 5.2: a 3-D waypoint around the quadcopter) with a progress
# reward, trained by PPO plus distillation from the privileged planner (bc_teacher: full, its plan labelled
# through the action's `toward`) on states the policy itself visits (DAgger labelling inside the compiled PPO
# program, with an aggregated label buffer). The distillation weight is annealed from 2 to 0 over the first half
# of the run; PPO alone finishes it. Training mixture: the thesis's random worlds plus wall, cup and small-sphere
# clutter worlds. The actor sees only the LiDAR image and the navigation vector.
# 13 M agent steps (130 M simulation steps, 2x the thesis's 65 M).
# Variants: configs/spherical_dagger_anchored.yaml (teacher kept to the end), configs/spherical_ppo.yaml (no
# teacher), configs/offset_dagger.yaml (the thesis's offset action), configs/thesis.yaml (the thesis's own run).
seed: 1
total_steps: 13_000_000   # agent steps (2x the thesis's 6.5 M; 130 M simulation steps)
scenario: {train: 0.24, train_walls: 0.15, train_cups: 0.08, train_deep_cups: 0.1, train_clutter: 0.12, beginner: 0.06, intermediate: 0.1, proficient: 0.05, expert: 0.1}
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
eval_every: 100
eval_episodes: 16
bc_coef: 2.0              # distillation weight at the start ...
bc_coef_final: 0.0        # ... annealed linearly to 0 ...
bc_anneal_fraction: 0.5   # ... over the first half of the run: PPO alone for the second
bc_labels: 512            # planner labels per update (of 16,384 samples), 2 envs per rollout step
bc_label_floor: 0.1       # envs are picked with probability ~ 0.1 + their max LiDAR closeness
bc_teacher: full          # the evaluation planner as the teacher
bc_buffer: 32768          # labelled samples kept from earlier updates (64 updates of 512)
bc_buffer_batch: 512      # of them in every minibatch's distillation term
