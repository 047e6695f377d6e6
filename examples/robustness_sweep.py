"""A robustness curve in one compiled program: vmap the evaluation over a perturbation's level.

    python examples/robustness_sweep.py                       # the shipped policy, LiDAR noise 0-1.5 m
    python examples/robustness_sweep.py --field wind_mps --levels 0,1,2,3 --episodes 64

The perturbations of `quadjax.worlds.perturb` are *values* of the environment params, so a sweep is `jax.vmap` over
params: every level runs in the same compiled episode loop, side by side.
"""

from __future__ import annotations

import argparse

import jax
import jax.numpy as jnp

import quadjax.env as qenv
from quadjax.evaluation.episodes import make_episode_runner
from quadjax.policies import load_policy_fn


def sweep(field: str, levels, scenario="intermediate", policy=None, episodes: int = 32, seed: int = 0,
          max_agent_steps: int | None = None) -> dict[str, jax.Array]:
    """Success, collision and progression rates (one per level) with ``field`` of `Perturbations` set to
    (level, level); ``policy`` as ``evaluate.py --policy`` (None: the shipped one)."""
    _, policy_fn = load_policy_fn(policy)
    # all perturbations present, all off; the policy's own env options (e.g. its action kind)
    env = qenv.make(scenario, perturb={}, **getattr(policy_fn, "env_options", {}))
    base = env.default_params
    run = make_episode_runner(env, policy_fn, episodes, max_agent_steps=max_agent_steps)

    def at(level):
        params = base.replace(perturb=base.perturb.replace(**{field: (level, level)}))
        out = run(jax.random.PRNGKey(seed), params)
        return {k: jnp.mean(out[k]) for k in ("success", "collision", "progression")}

    return jax.jit(jax.vmap(at))(jnp.asarray(levels, jnp.float32))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--field", default="lidar_noise_m", help="a range field of quadjax.worlds.perturb.Perturbations")
    p.add_argument("--levels", default="0,0.5,1,1.5")
    p.add_argument("--scenario", default="intermediate")
    p.add_argument("--policy", default=None)
    p.add_argument("--episodes", type=int, default=32)
    a = p.parse_args()
    levels = [float(x) for x in a.levels.split(",")]
    rates = sweep(a.field, levels, a.scenario, a.policy, a.episodes)
    print(f"{a.field:>16s}  success  collision  progression")
    for i, level in enumerate(levels):
        print(f"{level:16g}  {float(rates['success'][i]):7.0%}  {float(rates['collision'][i]):9.0%}  "
              f"{float(rates['progression'][i]):11.0%}")


if __name__ == "__main__":
    main()
