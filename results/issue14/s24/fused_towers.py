"""Issue 14, session 24: the actor's and critic's towers as one stacked computation, against flax's two towers.

    python results/issue14/s24/fused_towers.py [N=2048] [CALLS=30]

Forward + backward of sum(mean^2) + sum(value^2) on N random observations, the default config's network
(share_encoder false: two encoders, two MLPs). "fused": the same parameters stacked per layer at call time,
activations kept as (2, N, features), every layer one batched dot_general.
"""
import statistics
import sys
import time

import jax
import jax.numpy as jnp

from quadjax import ppo
from quadjax.config import default_config_path, load_yaml
from quadjax.networks import circular_pad

n = int(sys.argv[1]) if len(sys.argv) > 1 else 2048
calls = int(sys.argv[2]) if len(sys.argv) > 2 else 30
config = load_yaml(default_config_path())
net = ppo.make_network(config)
k1, k2, k3 = jax.random.split(jax.random.PRNGKey(0), 3)
obs = {"lidar": jax.random.uniform(k1, (n, 15, 15)), "nav": jax.random.normal(k2, (n, 12))}
params = net.init(k3, jax.tree.map(lambda x: x[:1], obs))
print(jax.tree.map(jnp.shape, params))


def fused_apply(p, o):
    p = p["params"]
    ea, ec = p["actor_encoder"], p["critic_encoder"]
    x = circular_pad(o["lidar"][..., None], 2, True)[..., 0]  # (N, 19, 19)
    kern = jnp.stack([ea["conv_0"]["kernel"][:, :, 0, 0], ec["conv_0"]["kernel"][:, :, 0, 0]])  # (2, 5, 5)
    bias = jnp.stack([ea["conv_0"]["bias"][0], ec["conv_0"]["bias"][0]])
    out = bias[:, None, None, None]
    for i in range(5):
        for j in range(5):
            tap = x[None, :, i:i + 15:2, j:j + 15:2]  # (1, N, 8, 8)
            out = out + tap * kern[:, i, j][:, None, None, None]
    h = out.reshape((2, n, 64))
    dk = jnp.stack([ea["dense"]["kernel"], ec["dense"]["kernel"]])
    db = jnp.stack([ea["dense"]["bias"], ec["dense"]["bias"]])
    h = jax.nn.relu(jnp.einsum("kbi,kio->kbo", h, dk) + db[:, None])
    h = jnp.concatenate([h, jnp.broadcast_to(o["nav"][None], (2, n, 12))], axis=-1)
    for layer in ("hidden_0", "hidden_1", "hidden_2"):
        w = jnp.stack([p["actor"][layer]["kernel"], p["critic"][layer]["kernel"]])
        b = jnp.stack([p["actor"][layer]["bias"], p["critic"][layer]["bias"]])
        h = jnp.tanh(jnp.einsum("kbi,kio->kbo", h, w) + b[:, None])
    mean = h[0] @ p["actor"]["head"]["kernel"] + p["actor"]["head"]["bias"]
    value = (h[1] @ p["critic"]["head"]["kernel"] + p["critic"]["head"]["bias"])[..., 0]
    return mean, p["log_std"], value


def loss(apply):
    def f(p, o):
        mean, log_std, value = apply(p, o)
        return jnp.sum(mean ** 2) + jnp.sum(value ** 2) + jnp.sum(log_std)
    return f


ref = jax.jit(net.apply)(params, obs)
got = jax.jit(fused_apply)(params, obs)
for a, b in zip(ref, got, strict=True):
    print("max abs diff", float(jnp.max(jnp.abs(a - b))), "bitwise", bool((a == b).all()))
variants = {
    "flax fwd": jax.jit(net.apply),
    "fused fwd": jax.jit(fused_apply),
    "flax fwd+bwd": jax.jit(jax.grad(loss(net.apply))),
    "fused fwd+bwd": jax.jit(jax.grad(loss(fused_apply))),
}
g1 = variants["flax fwd+bwd"](params, obs)
g2 = variants["fused fwd+bwd"](params, obs)
print("grad max rel diff", max(float(jnp.max(jnp.abs(a - b)) / (jnp.max(jnp.abs(a)) + 1e-12))
                               for a, b in zip(jax.tree.leaves(g1), jax.tree.leaves(g2), strict=True)))
for f in variants.values():
    jax.block_until_ready(f(params, obs))
times = {k: [] for k in variants}
for _ in range(calls):
    for k, f in variants.items():
        t0 = time.perf_counter()
        jax.block_until_ready(f(params, obs))
        times[k].append(time.perf_counter() - t0)
for k, v in times.items():
    print(f"{k:16s} median {1e3 * statistics.median(v):7.2f} ms  min {1e3 * min(v):7.2f} ms  (N={n})")
