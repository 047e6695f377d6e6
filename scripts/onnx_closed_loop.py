"""The exported policy in the loop, as on a flight computer (docs/how-to/export.md).

1. Exports the policy (``--policy``, default the shipped one) to ONNX and to NumPy.
2. Flies ``--episodes`` episodes per world with onnxruntime in a host loop over the simulator
   (`quadjax.export.writer.fly_host_policy`: one inference per agent step, 0.1 s of simulated time), and the same
   episodes with the JAX policy, and compares outcomes, episode lengths and final positions.
3. Measures the inference latency of one observation (batch 1, what the flight computer runs every 0.1 s):
   onnxruntime (one intra-op thread and the default), the NumPy reference, median and 99th percentile.

    python scripts/onnx_closed_loop.py --json closed_loop.json
"""

from __future__ import annotations

import argparse
import json
import platform
import tempfile
import time
from pathlib import Path

import jax
import numpy as np
import onnxruntime as ort

import quadjax.env as qenv
from quadjax.export import writer as qexport
from quadjax.policies import DEFAULT_POLICY
from quadjax.training.checkpoint import load_policy
from quadjax.training.ppo import make_policy_apply


def latency(fn, repeats: int) -> dict:
    for _ in range(50):
        fn()
    t = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        t.append(time.perf_counter() - t0)
    t = np.asarray(t) * 1e6
    return {"median_us": float(np.median(t)), "p99_us": float(np.percentile(t, 99))}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--policy", default="default")
    p.add_argument("--worlds", default="intermediate,expert")
    p.add_argument("--episodes", type=int, default=8)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--repeats", type=int, default=2000)
    p.add_argument("--json")
    a = p.parse_args()
    tmp = Path(tempfile.mkdtemp())
    qexport.export(a.policy, "onnx", tmp / "policy.onnx")
    qexport.export(a.policy, "numpy", tmp / "np")
    session = ort.InferenceSession(str(tmp / "policy.onnx"))
    loaded = load_policy(DEFAULT_POLICY if a.policy == "default" else a.policy)
    apply = jax.jit(lambda li, na: make_policy_apply(loaded.config)(loaded.params, loaded.obs_norm,
                                                                    {"lidar": li, "nav": na}))
    out = {"policy": a.policy, "machine": f"{platform.machine()}, {jax.devices()[0].device_kind}, "
           f"onnxruntime {ort.__version__}", "worlds": {}}
    for world in a.worlds.split(","):
        env = qenv.make(world)
        key = jax.random.PRNGKey(a.seed)
        t0 = time.perf_counter()
        by_onnx = qexport.fly_host_policy(env, lambda li, na: session.run(["action"], {"lidar": li, "nav": na})[0],
                                          key, a.episodes)
        t_onnx = time.perf_counter() - t0
        by_jax = qexport.fly_host_policy(env, lambda li, na: np.asarray(apply(li, na)), key, a.episodes)
        row = {
            "episodes": a.episodes,
            "onnx_success": int(by_onnx["success"].sum()), "jax_success": int(by_jax["success"].sum()),
            "onnx_collision": int(by_onnx["collision"].sum()), "jax_collision": int(by_jax["collision"].sum()),
            "same_outcome": int(np.sum((by_onnx["success"] == by_jax["success"])
                                       & (by_onnx["collision"] == by_jax["collision"]))),
            "same_length": int(np.sum(by_onnx["steps"] == by_jax["steps"])),
            "max_final_position_diff_m": float(np.abs(by_onnx["position"] - by_jax["position"]).max()),
            "agent_steps": int(by_onnx["steps"].sum()), "onnx_loop_s": t_onnx,
        }
        out["worlds"][world] = row
        print(world, row, flush=True)
    lidar = np.zeros((1, 15, 15), np.float32)
    lidar[0, 7, 5:9] = 0.6
    nav = np.zeros((1, 12), np.float32)
    nav[0, 9] = 5.0
    one = ort.SessionOptions()
    one.intra_op_num_threads = 1
    single = ort.InferenceSession(str(tmp / "policy.onnx"), one)
    import importlib.util

    spec = importlib.util.spec_from_file_location("policy_numpy", tmp / "np" / qexport.NUMPY_FORWARD_FILE)
    forward = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(forward)
    weights = forward.load(str(tmp / "np" / qexport.NUMPY_WEIGHTS_FILE))
    out["latency_batch1"] = {
        "onnxruntime_1_thread": latency(lambda: single.run(["action"], {"lidar": lidar, "nav": nav}), a.repeats),
        "onnxruntime_default": latency(lambda: session.run(["action"], {"lidar": lidar, "nav": nav}), a.repeats),
        "numpy_reference": latency(lambda: forward.act(weights, lidar, nav), a.repeats),
    }
    print(json.dumps(out["latency_batch1"], indent=1))
    if a.json:
        Path(a.json).parent.mkdir(parents=True, exist_ok=True)
        Path(a.json).write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
