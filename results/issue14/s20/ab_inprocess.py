"""In-process A/B of session 20's path evaluation (issue 14): the training update and the 64-env simulator
compiled twice in one process -- once with session 19's `quadjax.path.evaluate` / `_newton` (copied below,
patched in before tracing; the traced-program cache is off, since it keys on source files), once with the
current ones -- and timed alternately, so that the machine's drifting
load treats both alike.

    python results/issue14/s20/ab_inprocess.py [ROUNDS]

Each round times one taught update, one untaught update (default config, 64 envs) and 20 agent steps of the
64-env simulator (expert, offset action) for each side; medians over rounds are printed as JSON.
"""

from __future__ import annotations

import json
import os
import statistics
import sys
import time

os.environ["QUADJAX_PROGRAM_CACHE"] = "0"  # the traced-program cache keys on source files: both sides would share one

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402

import quadjax.env as qenv  # noqa: E402
from quadjax import path as qpath  # noqa: E402
from quadjax import ppo, scaling  # noqa: E402
from quadjax.config import default_config_path, load_yaml  # noqa: E402


# ---- session 19's evaluation (commit cb66280), verbatim in what it computes ------------------------------
def _segment_s19(path, u):
    n = path.num_waypoints
    k = jnp.clip(jnp.sum(path.u_waypoints <= u) - 1, 0, n - 2)
    left = jnp.clip(k, 1, n - 2)
    right = jnp.clip(k + 1, 1, n - 2)
    span = path.u_waypoints[k + 1] - path.u_waypoints[k]
    mu_r = jnp.clip((u - path.u_waypoints[k]) / jnp.where(span > 0, span, 1.0), 0.0, 1.0)
    return left, right, mu_r


def _quadratic_s19(path, j, u):
    s = u - path.u_waypoints[j]
    a, b, w = path.quad_a[j], path.quad_b[j], path.waypoints[j]
    return (a * s + b) * s + w, 2.0 * a * s + b, 2.0 * a


def evaluate_s19(path, u):
    u = jnp.asarray(u, jnp.float32)
    left, right, mu_r = _segment_s19(path, u)
    pl, dl, ddl = _quadratic_s19(path, left, u)
    pr, dr, ddr = _quadratic_s19(path, right, u)
    mu_f = 1.0 - mu_r
    return mu_f * pl + mu_r * pr, mu_f * dl + mu_r * dr, mu_f * ddl + mu_r * ddr


def newton_s19(eval_fn, position, u, lo, hi, iterations):
    def pos_fn(s):
        return eval_fn(s)[0]

    def d1_fn(s):
        return jax.jvp(pos_fn, (s,), (jnp.ones_like(s),))[1]

    def body(_, u):
        pos, d1 = jax.jvp(pos_fn, (u,), (jnp.ones_like(u),))
        d2 = jax.jvp(d1_fn, (u,), (jnp.ones_like(u),))[1]
        r = pos - position
        g = jnp.dot(r, d1)
        h = jnp.dot(d1, d1) + jnp.dot(r, d2)
        h = jnp.where(h > 1e-6, h, jnp.maximum(jnp.dot(d1, d1), 1e-6))
        step = jnp.clip(g / h, -2.0, 2.0)
        return jnp.clip(u - step, lo, hi)

    return jax.lax.fori_loop(0, iterations, body, u, unroll=True)


CURRENT = {"evaluate": qpath.evaluate, "_newton": qpath._newton}
S19 = {"evaluate": evaluate_s19, "_newton": newton_s19}


def use(funcs):
    for name, fn in funcs.items():
        setattr(qpath, name, fn)


def build(funcs):
    """Compile the taught and untaught update and the 64-env simulator with ``funcs`` patched in."""
    use(funcs)
    config = load_yaml(default_config_path()).replace(num_envs=64)
    trainer = ppo.make_trainer(config)
    scaled = scaling.ScaledTrainer(trainer, 1, scaling.make_mesh(None))
    runner = jax.block_until_ready(scaled.init())
    taught = scaled.compile_updates(runner, 1, True)
    untaught = scaled.compile_updates(runner, 1, False)
    env = qenv.make("expert")
    params = env.default_params
    _, state = jax.jit(env.batch_reset)(jax.random.split(jax.random.PRNGKey(0), 64), params)
    step = jax.vmap(env.step_env, in_axes=(0, 0, 0, None))
    keys = jax.random.split(jax.random.PRNGKey(1), 64)
    actions = env.action_space.zeros((64,))
    sim = jax.jit(lambda s: jax.lax.scan(lambda s, _: (step(keys, s, actions, params)[1], None), s, None,
                                         length=20)[0]).lower(state).compile()
    use(CURRENT)
    # warm-up
    runner, _ = taught(runner)
    runner, _ = untaught(runner)
    jax.block_until_ready(sim(state))
    return {"taught": taught, "untaught": untaught, "sim": sim, "runner": runner, "state": state,
            "batch": config.batch_size}


def timed(fn, arg):
    t0 = time.perf_counter()
    out = jax.block_until_ready(fn(arg))
    return time.perf_counter() - t0, out


def main() -> None:
    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    sides = {"s19": build(S19), "current": build(CURRENT)}
    times = {s: {"taught": [], "untaught": [], "sim": []} for s in sides}
    for _ in range(rounds):
        for name, side in sides.items():
            for kind in ("taught", "untaught"):
                dt, (side["runner"], _) = timed(side[kind], side["runner"])
                times[name][kind].append(dt)
            dt, _ = timed(side["sim"], side["state"])
            times[name]["sim"].append(dt)
    out = {}
    for name in sides:
        med = {k: statistics.median(v) for k, v in times[name].items()}
        b = sides[name]["batch"]
        out[name] = {"taught_agent_steps_per_s": b / med["taught"], "untaught_agent_steps_per_s": b / med["untaught"],
                     "sim_64_steps_per_s": 20 * 64 * 10 / med["sim"],
                     "rounds": {k: [round(x, 4) for x in v] for k, v in times[name].items()}}
    out["speedup"] = {k: out["current"][k] / out["s19"][k] for k in
                      ("taught_agent_steps_per_s", "untaught_agent_steps_per_s", "sim_64_steps_per_s")}
    out["device"] = jax.devices()[0].device_kind + f" x {jax.device_count()}"
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
