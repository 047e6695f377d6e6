"""Per-fusion profile of the simulator step (issue 14): XLA:CPU's own timing of every fusion (thunk) of the
compiled step, from a `jax.profiler` trace.

    python scripts/trace_fusions.py SCENARIO NUM_ENVS AGENT_STEPS [ACTION]

SCENARIO is a named scenario or "mixture" (the default config's training mixture); ACTION an action kind
("offset", "spherical"). Prints the total, the time per fusion kind (the name without its number) and the
45 most expensive fusions with their call counts."""
import sys, glob, gzip, json, collections, shutil
import jax, jax.numpy as jnp
import quadjax.env as qenv
scen, n, steps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
MIXTURE = {"train": 0.24, "train_walls": 0.15, "train_cups": 0.08, "train_deep_cups": 0.1, "train_clutter": 0.12,
           "beginner": 0.06, "intermediate": 0.1, "proficient": 0.05, "expert": 0.1}
extra = {"action": sys.argv[4]} if len(sys.argv) > 4 else {}
env = qenv.make(MIXTURE if scen == "mixture" else scen, **extra); params = env.default_params
_, state = jax.jit(env.batch_reset)(jax.random.split(jax.random.PRNGKey(0), n), params)
step = jax.vmap(env.step_env, in_axes=(0, 0, 0, None))
keys = jax.random.split(jax.random.PRNGKey(1), n); actions = env.action_space.zeros((n,))
@jax.jit
def run(s):
    return jax.lax.scan(lambda s, _: (step(keys, s, actions, params)[1], None), s, None, length=steps)[0]
jax.block_until_ready(run(state))
shutil.rmtree("/tmp/prof/trs", ignore_errors=True)
with jax.profiler.trace("/tmp/prof/trs", create_perfetto_trace=True):
    jax.block_until_ready(run(state))
d = json.load(gzip.open(glob.glob("/tmp/prof/trs/**/*.trace.json.gz", recursive=True)[0]))
ev = [e for e in d["traceEvents"] if e.get("ph") == "X"]
c = collections.Counter(); cnt = collections.Counter(); args = {}
for e in ev:
    c[e["name"]] += e.get("dur", 0); cnt[e["name"]] += 1; args[e["name"]] = e.get("args", {})
tot = c["ThunkExecutor::Execute (wait for completion)"] or max(c.values())
print("total ms", tot / 1e3)
kinds = collections.Counter()
for k, v in c.items():
    if "fusion" in k or k.startswith(("gather", "dot", "reduce", "custom", "sort", "scatter")):
        kinds[k.split(".")[0]] += v
for k, v in kinds.most_common(15): print(f"  kind {v/1e3:8.1f} ms {k}")
for k, v in c.most_common(45): print(f"{v/1e3:9.2f} ms {cnt[k]:6d} {k[:90]}")

if len(sys.argv) > 5 and sys.argv[5] == "--where":  # where the top fusions come from (the HLO's metadata)
    import re
    text = run.lower(state).compile().as_text()
    for k, v in c.most_common(60):
        m = re.search(r"^\s*(ROOT )?%" + re.escape(k) + r" = .*$", text, re.M)
        if m:
            line = m.group(0)
            src = re.findall(r'op_name="([^"]*)"', line)
            print(f"{v/1e3:8.2f} ms {k:36s} {src[0][-110:] if src else line.strip()[:140]}")
