r"""Outcomes of a few fixed episodes, the reference of tests/evaluation/test_regression.py.

    python scripts/regression_episodes.py > tests/data/regression_episodes.json
    XLA_FLAGS="--xla_backend_optimization_level=0 --xla_cpu_use_fusion_emitters=false" \
        python scripts/regression_episodes.py

The second form compiles as the suite does (tests/conftest.py). The recorded ``shipped_expert`` case comes from it, the
others from the first.

Rerun (and commit the file) only when a change is *meant* to change results -- a new shipped policy, a
fidelity fix -- and say so in the commit; a refactor must leave the file as it is.
"""

from __future__ import annotations

import json
import sys

import jax
import numpy as np

CASES = (  # (name, scenario, policy: None = shipped, "zero" = the controller alone, episodes, seed)
    ("controller_beginner", "beginner_off_path", "zero", 4, 7),
    ("shipped_expert", "expert", None, 4, 11),  # the shipped default: the spherical action, the "dob" controller
    ("spherical_expert", "expert", "spherical", 4, 11),  # the earlier default (quadjax/policies/spherical)
    ("offset_expert", "expert", "offset", 4, 11),  # the offset-action student (quadjax/policies/offset)
)
KEYS = ("success", "collision", "progression", "ape_m", "episode_return", "sim_steps")


def outcomes() -> dict:
    import quadjax.env as qenv
    from quadjax.evaluation.episodes import make_episode_runner
    from quadjax.policies import load_policy_fn

    out = {}
    for name, scenario, policy_arg, episodes, seed in CASES:
        _, policy = load_policy_fn(policy_arg)
        env = qenv.make(scenario, **getattr(policy, "env_options", {}))  # e.g. the spherical action
        res = make_episode_runner(env, policy, episodes)(jax.random.PRNGKey(seed), env.default_params)
        out[name] = {k: np.asarray(res[k], np.float64).tolist() for k in KEYS}
    return out


if __name__ == "__main__":
    json.dump(outcomes(), sys.stdout, indent=1)
    sys.stdout.write("\n")
