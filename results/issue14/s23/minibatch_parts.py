"""Issue 14, session 23: what one minibatch gradient step of the default config costs, by parts, untraced.

    python results/issue14/s23/minibatch_parts.py [N=2048] [CALLS=30]

The default config's network on N random observations (LiDAR closeness in [0, 1], navigation values ~ N(0, 1)),
each variant jitted and called alternately CALLS times (medians): the forward pass, the forward and backward pass
of a scalar of all outputs, the same for the actor alone / critic alone (the other's output unused), and the
MLPs alone on fixed encoder features (the conv encoders cut out).
"""
import statistics
import sys
import time

import jax
import jax.numpy as jnp

from quadjax import ppo
from quadjax.config import default_config_path, load_yaml

n = int(sys.argv[1]) if len(sys.argv) > 1 else 2048
calls = int(sys.argv[2]) if len(sys.argv) > 2 else 30
config = load_yaml(default_config_path())
net = ppo.make_network(config)
k1, k2, k3 = jax.random.split(jax.random.PRNGKey(0), 3)
obs = {"lidar": jax.random.uniform(k1, (n, 15, 15)), "nav": jax.random.normal(k2, (n, 12))}
params = net.init(k3, jax.tree.map(lambda x: x[:1], obs))


def out_sum(p, o, which="both"):
    mean, log_std, value = net.apply(p, o)
    if which == "actor":
        return jnp.sum(mean ** 2)
    if which == "critic":
        return jnp.sum(value ** 2)
    return jnp.sum(mean ** 2) + jnp.sum(value ** 2) + jnp.sum(log_std)


variants = {
    "forward": jax.jit(lambda p, o: net.apply(p, o)),
    "fwd+bwd both": jax.jit(jax.grad(out_sum)),
    "fwd+bwd actor": jax.jit(jax.grad(lambda p, o: out_sum(p, o, "actor"))),
    "fwd+bwd critic": jax.jit(jax.grad(lambda p, o: out_sum(p, o, "critic"))),
}
for k, f in variants.items():
    t0 = time.perf_counter()
    jax.block_until_ready(f(params, obs))
    print(f"{k:16s} first call (compile) {time.perf_counter() - t0:.2f} s")
times = {k: [] for k in variants}
for _ in range(calls):
    for k, f in variants.items():
        t0 = time.perf_counter()
        jax.block_until_ready(f(params, obs))
        times[k].append(time.perf_counter() - t0)
for k, v in times.items():
    print(f"{k:16s} median {1e3 * statistics.median(v):7.2f} ms  min {1e3 * min(v):7.2f} ms  (N={n})")
