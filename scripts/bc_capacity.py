"""How well can each actor network fit the planner's labels? (issue 11: is the student's encoder the limit?)

The students' distillation loss stops falling at about 0.024 (|mu - a_teacher|^2 summed over the two action
axes, i.e. about 1.1 m RMS per axis) whatever the teacher. This script separates capacity from everything
else that happens in a training run:

1. **Data.** The shipped policy (stochastic, its own log-std) flies ``--envs`` environments of the
   ``--config``'s training mixture for ``--steps`` agent steps; at every step ``--labels`` envs (picked as
   training picks them: probability ~ floor + max LiDAR closeness) are labelled by the ``--teacher`` planner.
   The observations are normalised with the shipped policy's statistics (what a student sees).
2. **Fit.** Each candidate actor (encoder + MLP -> action mean; the critic is not trained) is regressed on
   the labels with Adam for ``--epochs`` epochs; the mean squared error on a held-out fifth of the
   *episodes* is printed, with the fitted network's parameter count and its forward+backward time per
   sample on this CPU.

    python scripts/bc_capacity.py --json results/issue11/s6/bc_capacity.json
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

import jax
import jax.numpy as jnp
import numpy as np
import optax

from quadjax import config as qconfig
from quadjax.checkpoint import load_policy
from quadjax.normalization import normalize_obs
from quadjax.planner import TEACHERS, plan_actions
from quadjax.policy import DEFAULT_POLICY
from quadjax.ppo import distribution, make_env, make_network

#: name -> TrainConfig overrides of the actor's network (the thesis network first).
CANDIDATES: dict[str, dict] = {
    "thesis (1 ch, 32)": {},
    "conv 8 ch, 64": {"conv_features": (8,), "encoder_features": 64},
    "conv 16 ch, 64": {"conv_features": (16,), "encoder_features": 64},
    "conv 8-16 ch (2 layers, stride 2, 1), 64": {"conv_features": (8, 16), "conv_stride": 1, "encoder_features": 64},
    "thesis encoder, MLP 256-256": {"actor_hidden": (256, 256)},
    "conv 16 ch, 128, MLP 256-256": {"conv_features": (16,), "encoder_features": 128, "actor_hidden": (256, 256)},
}


def collect(config_path: str, envs: int, steps: int, labels: int, teacher: str, seed: int):
    shipped = load_policy(DEFAULT_POLICY)
    cfg = qconfig.load_yaml(config_path)
    env = make_env(cfg)
    params = env.default_params
    net = make_network(shipped.config)
    planner = TEACHERS[teacher]

    def norm(obs):
        return normalize_obs(shipped.obs_norm, obs, shipped.config.obs_norm, shipped.config.obs_clip)

    def step(carry, key):
        state, obs = carry
        k_pick, k_act, k_env = jax.random.split(key, 3)
        near = jnp.max(obs["lidar"].reshape(envs, -1), axis=-1)
        w = cfg.bc_label_floor + near
        pick = jax.random.choice(k_pick, envs, (labels,), replace=False, p=w / jnp.sum(w))
        label = plan_actions(jax.tree.map(lambda x: x[pick], state), params, planner)
        nobs = norm(obs)
        mean, log_std, _ = net.apply(shipped.params, nobs)
        action = jnp.clip(distribution(mean, log_std).sample(seed=k_act), -1.0, 1.0)
        obs2, state2, _, term, trunc, _ = jax.vmap(env.step, in_axes=(0, 0, 0, None))(
            jax.random.split(k_env, envs), state, action, params
        )
        rec = (jax.tree.map(lambda x: x[pick], nobs), label, pick)
        return (state2, obs2), (rec, term | trunc)

    @jax.jit
    def run(key):
        k0, k1 = jax.random.split(key)
        obs, state = jax.vmap(env.reset, in_axes=(0, None))(jax.random.split(k0, envs), params)
        _, (rec, done) = jax.lax.scan(step, (state, obs), jax.random.split(k1, steps))
        return rec, done

    (obs, label, pick), done = jax.device_get(run(jax.random.PRNGKey(seed)))
    # episode id of every labelled sample, for an episode-level train/validation split
    episode = np.cumsum(np.concatenate([np.zeros((1, envs), bool), done[:-1]], 0), axis=0) * envs + np.arange(envs)
    ep = np.take_along_axis(episode, pick, axis=1).reshape(-1)
    obs = {k: v.reshape(-1, *v.shape[2:]) for k, v in obs.items()}
    return obs, label.reshape(-1, label.shape[-1]), ep


def fit(overrides: dict, obs, label, train_idx, val_idx, epochs: int, seed: int, batch: int = 512):
    cfg = dataclasses.replace(qconfig.TrainConfig(), share_encoder=False, **overrides)
    net = make_network(cfg)
    params = net.init(jax.random.PRNGKey(seed), jax.tree.map(lambda x: x[:1], obs))
    n_params = sum(x.size for x in jax.tree.leaves(params["params"]) if x is not None)
    steps = epochs * (len(train_idx) // batch)
    tx = optax.adam(optax.cosine_decay_schedule(1e-3, steps))
    opt = tx.init(params)

    def loss(p, o, y):
        mean, _, _ = net.apply(p, o)
        return jnp.mean(jnp.sum(jnp.square(mean - y), -1))

    @jax.jit
    def epoch(carry, key):
        def mb(c, idx):
            p, s = c
            o = jax.tree.map(lambda x: x[idx], obs_t)
            g = jax.grad(loss)(p, o, lab_t[idx])
            u, s = tx.update(g, s, p)
            return (optax.apply_updates(p, u), s), None

        perm = jax.random.permutation(key, len(train_idx))[: (len(train_idx) // batch) * batch].reshape(-1, batch)
        return jax.lax.scan(mb, carry, perm)[0]

    obs_t = jax.tree.map(lambda x: jnp.asarray(x[train_idx]), obs)
    lab_t = jnp.asarray(label[train_idx])
    obs_v = jax.tree.map(lambda x: jnp.asarray(x[val_idx]), obs)
    lab_v = jnp.asarray(label[val_idx])
    carry = (params, opt)
    for k in jax.random.split(jax.random.PRNGKey(seed + 1), epochs):
        carry = epoch(carry, k)
    params = carry[0]
    eval_loss = jax.jit(loss)
    val = float(eval_loss(params, obs_v, lab_v))
    train = float(eval_loss(params, jax.tree.map(lambda x: x[:len(val_idx)], obs_t), lab_t[:len(val_idx)]))
    # forward + backward time per sample at a PPO minibatch size (2,048)
    o = jax.tree.map(lambda x: x[:2048], obs_t)
    y = lab_t[:2048]
    g = jax.jit(jax.grad(loss))
    jax.block_until_ready(g(params, o, y))
    t0 = time.perf_counter()
    for _ in range(20):
        jax.block_until_ready(g(params, o, y))
    us = (time.perf_counter() - t0) / 20 / 2048 * 1e6
    return {"val_mse": val, "train_mse": train, "params": int(n_params), "fwd_bwd_us_per_sample": us}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--config", default="configs/deep_full.yaml", help="training mixture to fly")
    p.add_argument("--teacher", default="full", choices=sorted(TEACHERS))
    p.add_argument("--envs", type=int, default=64)
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--labels", type=int, default=16, help="labelled envs per step")
    p.add_argument("--epochs", type=int, default=30)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--only", action="append", help="fit only these candidates (substring match)")
    p.add_argument("--fractions", default="1", help="comma-separated fractions of the training episodes to fit "
                   "on (a data-scaling check: does the validation error fall with more labels?)")
    p.add_argument("--json", help="write the results here")
    a = p.parse_args()
    t0 = time.perf_counter()
    obs, label, ep = collect(a.config, a.envs, a.steps, a.labels, a.teacher, a.seed)
    print(f"{len(label)} labels from {len(np.unique(ep))} episodes in {time.perf_counter() - t0:.0f} s; "
          f"label variance {float(np.sum(np.var(label, 0))):.4f}", flush=True)
    rng = np.random.default_rng(a.seed)
    eps = np.unique(ep)
    val_eps = rng.choice(eps, len(eps) // 5, replace=False)
    is_val = np.isin(ep, val_eps)
    train_idx, val_idx = np.flatnonzero(~is_val), np.flatnonzero(is_val)
    out = {"config": a.config, "teacher": a.teacher, "labels": len(label), "train": len(train_idx),
           "val": len(val_idx), "label_var": float(np.sum(np.var(label, 0))), "results": {}}
    train_eps = np.setdiff1d(eps, val_eps)
    for fraction in (float(f) for f in a.fractions.split(",")):
        keep = rng.choice(train_eps, max(1, int(round(fraction * len(train_eps)))), replace=False)
        sub = np.flatnonzero(np.isin(ep, keep) & ~is_val)
        for name, overrides in CANDIDATES.items():
            if a.only and not any(s in name for s in a.only):
                continue
            r = fit(overrides, obs, label, sub, val_idx, a.epochs, a.seed)
            r["train_labels"] = len(sub)
            out["results"][f"{name} @ {fraction:g}"] = r
            print(f"{name:45s} x{fraction:<5g} ({len(sub):6d} labels) val {r['val_mse']:.4f}  "
                  f"train {r['train_mse']:.4f}  params {r['params']:7d}  "
                  f"fwd+bwd {r['fwd_bwd_us_per_sample']:.2f} us/sample", flush=True)
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
