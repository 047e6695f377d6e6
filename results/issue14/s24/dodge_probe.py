"""Session 24: the learning test (tests/test_train.py::test_ppo_learns_to_avoid_an_obstacle_on_the_path) on this
machine, for several training seeds, with the deterministic policy's evaluation every 10 updates.

    XLA_FLAGS=--xla_backend_optimization_level=0 python results/issue14/s24/dodge_probe.py SEEDS UPDATES [EPISODES]

The test's world, config and evaluator; prints success / collision rates after 0, 10, 20, ... updates.
"""
import sys
import tempfile
from pathlib import Path

import jax
import yaml

from quadjax import ppo, scaling
from quadjax.config import load_yaml
from quadjax.evaluation import make_policy_evaluator

REPO = Path(__file__).resolve().parents[3]
seeds = [int(s) for s in sys.argv[1].split(",")]
updates = int(sys.argv[2])
episodes = int(sys.argv[3]) if len(sys.argv) > 3 else 8
config = load_yaml(REPO / "configs" / "smoke.yaml")
trainer = ppo.make_trainer(config)
scaled = scaling.ScaledTrainer(trainer, 1, scaling.make_mesh())
init = jax.jit(trainer.init)
with tempfile.TemporaryDirectory() as tmp:
    world = Path(tmp) / "dodge.yaml"
    world.write_text(yaml.safe_dump({
        "waypoints": [[0, 0, 0], [15, 0.5, 0], [30, 0, 0]],
        "obstacles": [{"center": [12, 0, 0], "radius": 3}],
        "start_noise_m": 1.0,
    }))
    compiled = None
    for seed in seeds:
        dodge = config.replace(scenario=str(world), env_overrides={}, seed=seed)
        env_params = ppo.make_env(dodge).default_params
        evaluate = make_policy_evaluator(trainer, num_episodes=episodes)
        runner = init(ppo.seed_key(seed), env_params)
        line = []
        for u in range(updates + 1):
            if u % 10 == 0:
                r = evaluate(runner.train_state.params, runner.obs_norm, env_params)
                line.append(f"{u}:{float(r['eval_success_rate']):.2f}/{float(r['eval_collision_rate']):.2f}")
            if u == updates:
                break
            runner = scaled.put_runner(runner)
            if compiled is None:
                compiled = scaled.compile_updates(runner, 1)
            runner, _ = jax.device_get(compiled(runner, env_params))
        print(f"seed {seed}: success/collision after updates " + " ".join(line), flush=True)
