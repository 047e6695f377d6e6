"""The student's action along the privileged planner's own flight (issue 11 diagnostic).

    python scripts/student_on_teacher_path.py --scenario dead_end --policy runs/X --episodes 2

The planner flies the world; at every agent step the student is asked what it would do with the same
observation. Where the student agrees the failure is compounding error (it never reaches the teacher's states);
where it does not, it is the student's mapping from what it sees to the action. Prints, per 5 m of x, the
teacher's and the student's mean |action| and the mean squared difference, and the lateral distance.
"""

from __future__ import annotations

import argparse

import jax
import jax.numpy as jnp
import numpy as np

import quadjax.env as qenv
from quadjax.evaluation import call_policy, freeze_finished
from quadjax.policy import load_policy_fn


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scenario", default="dead_end")
    p.add_argument("--policy", default=None, help="run directory (default: the shipped policy)")
    p.add_argument("--episodes", type=int, default=2)
    p.add_argument("--steps", type=int, default=900)
    a = p.parse_args()
    env = qenv.make(a.scenario)
    params = env.default_params
    _, teacher = load_policy_fn("planner")
    _, student = load_policy_fn(a.policy)

    @jax.jit
    def fly(key):
        obs, state = jax.vmap(env.reset_env, in_axes=(0, None))(jax.random.split(key, a.episodes), params)

        def body(carry, k):
            obs, state, alive = carry
            act_t = call_policy(teacher, obs, k, state, params)
            act_s = call_policy(student, obs, k, state, params)
            obs2, state2, _, term, trunc, _ = jax.vmap(env.step_env, in_axes=(0, 0, 0, None))(
                jax.random.split(k, a.episodes), state, act_t, params)
            ended = ~alive
            carry = (freeze_finished(ended, obs, obs2), freeze_finished(ended, state, state2), alive & ~(term | trunc))
            return carry, (state.quad[:, 0:3], act_t, act_s, alive)

        _, out = jax.lax.scan(body, (obs, state, jnp.ones(a.episodes, bool)), jax.random.split(key, a.steps))
        return out

    pos, act_t, act_s, alive = (np.asarray(x) for x in fly(jax.random.PRNGKey(5)))
    x, lat = pos[..., 0], np.hypot(pos[..., 1], pos[..., 2])
    print("x [m]   lateral [m]   |a| teacher   |a| student   mean sq. diff")
    for lo in range(0, 80, 5):
        m = alive & (x >= lo) & (x < lo + 5)
        if m.any():
            nt, ns = np.linalg.norm(act_t[m], axis=-1).mean(), np.linalg.norm(act_s[m], axis=-1).mean()
            d = np.sum((act_t[m] - act_s[m]) ** 2, axis=-1).mean()
            print(f"{lo:3d}-{lo + 5:<3d}   {lat[m].mean():6.2f}        {nt:5.2f}         {ns:5.2f}         {d:6.3f}")


if __name__ == "__main__":
    main()
