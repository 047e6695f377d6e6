# One shared, decentralised policy for the swarm (docs/swarm.md, "Training"): `python train.py --config
# configs/swarm.yaml`.
#
# Every agent of 16 worlds of 8 quadcopters flies the same network on its own observation (the LiDAR image, in
# which the other agents appear as 2 m bubbles, and the navigation vector; nothing privileged), and every agent's
# experience goes into one PPO batch of the same compiled program (quadjax.swarm.batched: 16 worlds x 8 agents
# = 128 envs). A world resets when all its agents have ended; the steps of an agent that has ended before are
# left out of the loss (the masked PPO of quadjax.training.ppo).
# Worlds per scenario, fixed for the run: 8 swap, 4 crossing, 4 swap-spheres (the suite's swap-8, crossing-8 and
# swap-8-spheres at their default geometry; the formation turned at random each episode), each agent with the
# disturbance-observer controller, as `evaluate.py --suite swarm` flies them.
# No teacher: the run starts from the single-agent `spherical_wind` policy (init_policy: its weights and observation
# statistics; the network fields below are its own) and fine-tunes it with PPO alone, at a tenth of its learning
# rate, in its reward without the needless-offset term (in still air).
# The policy shipped as `--policy swarm` (quadjax/policies/swarm) is this run (seed 0); RESULTS.md "Swarm".
# 16.8 M agent steps (512 updates of 32,768): 16-18,000 agent steps/s on 2 idle CPU cores, about 16 min (33 min
# measured with the cores shared).
seed: 0
total_steps: 16_777_216   # agent steps: 512 updates of 128 envs x 256 steps
scenario: {swap: 2, crossing: 1, swap-spheres: 1}
swarm: {num_agents: 8}    # any quadjax.swarm.make option too (radius_m, agent_bubble_m, ...)
init_policy: spherical_wind   # quadjax/policies/spherical_wind: the earlier single-agent default
env_overrides:            # spherical_wind's action and controller (a swarm's default) and its reward
  action: spherical
  controller: dob
  reward: {r_collision: -10000, progress_per_m: 50.0}
num_envs: 128             # agents: 16 worlds of 8
num_steps: 256            # agent steps per env per update (an episode: ~160 to the goal, at most 480)
num_epochs: 4
num_minibatches: 8
learning_rate: 5.0e-5
lr_schedule: linear
gamma: 0.995
gae_lambda: 0.95
clip_eps: 0.2
vf_coef: 0.5
ent_coef: 0.0
max_grad_norm: 0.5
reward_scale: 0.01
obs_norm: nav
share_encoder: false      # the shipped policy's network
log_std_init: -0.5
checkpoint_every: 32
eval_every: 64            # 16 episodes of each scenario, every agent (quadjax.training.evaluator)
eval_episodes: 16
