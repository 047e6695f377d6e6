# Issue 11, session 8: configs/dagger.yaml with the `far` teacher (quadjax.planner.TEACHERS["far"]: the
# evaluation planner with a 25 m horizon, the LiDAR's range, instead of 20 m). Why: on the dead end the
# students start their detour too late and too weakly (session 7: a third of the planner's action at x = 30-35
# m), and the planner's own onset is set by its horizon: the shell's bottom enters a 20 m plan at x ~ 32, a
# 25 m plan at x ~ 27, which is where the PPO-only policies (dead-end 100 %) start theirs
# (docs/figures/dead_end_lateral_ppo.png). As a policy the far planner passes dead_end 10/10 and proficient and
# expert 30/30 each (seed 12345; results/issue11/s8/planner_far_pe_s12345_30ep.*). One change against
# dagger.yaml (bc_teacher full -> far).
# Result (session 8, 1 training seed, S = 12345 / 31337): random worlds 98.3 %, dead-end 0 / 0 %, wall_gap
# 70 / 66 %, forest 61 / 68 %: the student's onset did not move (docs/figures/dead_end_lateral_far.png). Not shipped.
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
bc_teacher: far           # the evaluation planner with a 25 m horizon
bc_buffer: 32768          # labelled samples kept from earlier updates (64 updates of 512)
bc_buffer_batch: 512      # of them in every minibatch's distillation term
