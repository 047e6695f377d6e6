"""dead_end (128 sphere slots) against expert (16) in the simulator benchmark, one process (issue 14).

    python results/issue14/s18/dead_end_ratio.py [NUM_ENVS] [ROUNDS]

Both programs are `quadjax.benchmark.bench_sim`'s (zero action, no reset, 100 agent steps of 10 sub-steps),
compiled and warmed up first, then timed alternately ROUNDS times; prints sim steps/s per round, the ratio of
the round's times and the median ratio.
"""

from __future__ import annotations

import statistics
import sys
import time

import jax

import quadjax
import quadjax.env as qenv


def program(scenario: str, n: int, agent_steps: int = 100):
    env = qenv.make(scenario)
    params = env.default_params
    _, state = jax.jit(env.batch_reset)(jax.random.split(jax.random.PRNGKey(0), n), params)
    step = jax.vmap(env.step_env, in_axes=(0, 0, 0, None))
    keys = jax.random.split(jax.random.PRNGKey(1), n)
    actions = env.action_space.zeros((n,))

    @jax.jit
    def run(s):
        return jax.lax.scan(lambda s, _: (step(keys, s, actions, params)[1], None), s, None, length=agent_steps)[0]

    jax.block_until_ready(run(state))
    return run, state, n * agent_steps * env.num_sim_substeps


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 512
    rounds = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    print("xla option in effect:", quadjax.XLA_CPU_CONFIGURED, " envs:", n)
    progs = {name: program(name, n) for name in ("expert", "dead_end")}
    ratios = []
    for r in range(rounds):
        dt = {}
        for name, (run, state, _) in progs.items():
            t0 = time.perf_counter()
            jax.block_until_ready(run(state))
            dt[name] = time.perf_counter() - t0
        ratios.append(dt["dead_end"] / dt["expert"])
        rate = {k: progs[k][2] / v for k, v in dt.items()}
        print(f"round {r + 1}: expert {rate['expert']:,.0f}  dead_end {rate['dead_end']:,.0f} sim steps/s"
              f"  ratio {ratios[-1]:.2f}", flush=True)
    print(f"median ratio {statistics.median(ratios):.2f}")


if __name__ == "__main__":
    main()
