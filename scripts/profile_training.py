"""Where one PPO update of the default config spends its time (docs/performance.md).

    python scripts/profile_training.py --json profile.json   [--config C]

Decomposition by compiled variants of the real program, each timed after its warm-up (medians of
``--repeats``):

* the whole update (`quadjax.bench.measure.bench_train`, the default config: 64 envs x 256 steps, 4 epochs of 8
  minibatches, 512 planner labels, the label ring);
* the same update with 1 epoch: (T_4 - T_1) / 3 is one epoch of minibatch gradient steps, T_1 minus that
  is the rollout (env, policy forward, teacher labels, value of the last observation) plus GAE;
* the same update without distillation (``bc_coef = bc_coef_final = 0``: no teacher labels, no distillation
  term, no ring): T_4 - T_nobc is what distillation costs;
* the environment alone on the training mixture (`quadjax.bench.measure.bench_env`, random actions, auto-reset)
  and the simulator alone (`bench_sim`, zero action, no reset), 256 agent steps of 64 envs;
* the LiDAR scan alone (`quadjax.sim.lidar.scan` of 64 envs, 256 times) and the policy's forward pass alone
  (64 observations, 256 times).

Every figure is seconds per update (16,384 agent steps). The parts overlap (the env contains the LiDAR), so
the shares are read against the whole update, not summed.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import jax
import jax.numpy as jnp

from quadjax.bench import measure as benchmark
from quadjax.sim import lidar as qlidar
from quadjax.training import ppo, task
from quadjax.training.config import default_config_path, load_yaml


def _median_s(fn, arg, repeats: int) -> float:
    jax.block_until_ready(fn(arg))  # compile + warm-up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        jax.block_until_ready(fn(arg))
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--json", default=None, help="write the figures here")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--config", default=None, help="training config (default: configs/default.yaml)")
    a = p.parse_args()
    config = load_yaml(a.config or default_config_path())
    n, steps = config.num_envs, config.num_steps
    per_update = n * steps
    out: dict = {"config": str(a.config or default_config_path()), "num_envs": n, "num_steps": steps,
                 "num_epochs": config.num_epochs, "num_minibatches": config.num_minibatches,
                 "device": benchmark._device(), "repeats": a.repeats}

    def update_s(**changes) -> float:
        # the taught update (with distillation), whatever the run's schedule does after its anneal
        run = benchmark.bench_train(n, config=config.replace(**changes), updates=a.repeats, untaught=False)
        return per_update / run["agent_steps_per_s"]

    t4 = update_s()
    t1 = update_s(num_epochs=1)
    t_nobc = update_s(bc_coef=0.0, bc_coef_final=0.0)
    epoch = (t4 - t1) / (config.num_epochs - 1)
    out["update_s"] = t4
    out["one_epoch_s"] = epoch
    out["rollout_and_gae_s"] = t1 - epoch
    out["distillation_s"] = t4 - t_nobc

    env = task.make_env(config)
    mixture = config.scenario if isinstance(config.scenario, str) else dict(config.scenario)
    env_run = benchmark.bench_env(n, scenario=mixture, agent_steps=steps, repeats=a.repeats)
    sim_run = benchmark.bench_sim(n, scenario=mixture, agent_steps=steps, repeats=a.repeats)
    out["env_s"] = per_update / env_run["agent_steps_per_s"]
    out["sim_s"] = per_update / sim_run["agent_steps_per_s"]

    params = env.default_params
    obs, states = jax.jit(env.batch_reset)(jax.random.split(jax.random.PRNGKey(0), n), params)
    scan = jax.vmap(qlidar.scan, in_axes=(0, 0, 0, 0, 0, None))

    @jax.jit
    def lidar_loop(states):
        def body(c, i):
            d = scan(states.quad[:, 0:3] + 0.01 * i, states.quad[:, 3:6], states.world.centers,
                     states.world.radii, states.world.mask, params.lidar_range_m)
            return c + jnp.sum(d), None

        return jax.lax.scan(body, jnp.zeros(()), jnp.arange(steps, dtype=jnp.float32))[0]

    out["lidar_s"] = _median_s(lidar_loop, states, a.repeats)

    network = ppo.make_network(config)
    net_params = network.init(jax.random.PRNGKey(1), jax.tree.map(lambda x: x[:1], obs))

    @jax.jit
    def forward_loop(obs):
        def body(c, i):
            o = jax.tree.map(lambda x: x + 1e-3 * i, obs)
            mean, _, value = network.apply(net_params, o)
            return c + jnp.sum(mean) + jnp.sum(value), None

        return jax.lax.scan(body, jnp.zeros(()), jnp.arange(steps, dtype=jnp.float32))[0]

    out["forward_s"] = _median_s(forward_loop, obs, a.repeats)
    out["shares_of_update"] = {k: round(out[k] / t4, 3) for k in (
        "rollout_and_gae_s", "env_s", "sim_s", "lidar_s", "forward_s", "distillation_s", "one_epoch_s")}
    out["epochs_share"] = round(config.num_epochs * epoch / t4, 3)
    text = json.dumps(out, indent=2)
    print(text)
    if a.json:
        Path(a.json).parent.mkdir(parents=True, exist_ok=True)
        Path(a.json).write_text(text + "\n")


if __name__ == "__main__":
    main()
