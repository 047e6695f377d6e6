# Issue 11, session 9: configs/dagger.yaml with one change, the policy's initial log-std -1.2 (std 0.30) instead
# of -0.5 (0.61). Why: DAgger labels the states the *deployed* policy reaches (Ross et al. 2011), but the
# rollouts here sample from the Gaussian (std 0.63 -> 0.42 in action units over the run, 4-6 m of waypoint
# offset per step; results/issue11/s8/dagger_s3_run/metrics.jsonl) while evaluation flies its mean; a
# narrower Gaussian puts the labelled states nearer the evaluated ones.
# Result (session 9, seed 1, S = 12345 / 31337, RESULTS.md): intermediate 100 / 98, proficient 96 / 98, expert
# 88 / 97, dead-end 0 / 0, wall_gap 63 / 62, forest 69 / 73, slalom 92 / 97 %: worse on wall_gap. Not shipped.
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
log_std_init: -1.2         # exploration std 0.30 at the start (dagger: 0.61)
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
