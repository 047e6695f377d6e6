"""Dependency-free forward pass of an exported quadjax policy (NumPy only; no JAX, no Flax).

``python -m quadjax.export RUN --format numpy --out DIR`` copies this file, unchanged, to ``DIR/policy_numpy.py``
beside ``DIR/policy.npz``; on a flight computer only NumPy is needed:

    import numpy as np
    from policy_numpy import load, act
    weights = load("policy.npz")
    action, offset_m = act(weights, lidar, nav)   # lidar (N, 15, 15) closeness, nav (N, 12)

Inputs (batch N first; see ``docs/how-to/export.md`` for how a flight computer computes them):

* ``lidar`` (N, rows, cols) float32: closeness 1 - d / d_max in [0, 1] of the body-frame scan, rows = elevations
  -90 ... +90 deg, columns = azimuths -180 + 24 k deg (thesis eq 3.30);
* ``nav`` (N, 12) float32: attitude / pi, the path's normal and binormal at the lookahead point in the body
  frame, the vector to the lookahead point in the body frame [m] (thesis eq 3.28-3.29).

Outputs: ``action`` (N, 2) in [-1, 1], the deterministic policy (the Gaussian's mean, clipped), and
``offset_m`` = action * action_scale_m, the lateral offset (c_n, c_b) [m] of the next waypoint along the path's
normal and binormal at the lookahead point (eq 3.26-3.27). A policy of the spherical action (thesis 5.2) gives
``action`` (N, 3) and, in place of ``offset_m``, its waypoint (azimuth = pi a_0, elevation = pi / 2 a_1 [rad],
radius = waypoint_radius_m (a_2 + 1) / 2 [m]); ``meta["physical_name"]`` says which.

The network is the one `quadjax.agents.networks.ActorCritic` computes for its actor: observation normalisation,
circular-padded strided convolutions (NHWC), an optional dense layer with ReLU, concatenation with ``nav``,
the actor MLP and its linear head. Weights are stored under the names ``conv_<i>_kernel`` (k, k, C_in, C_out),
``conv_<i>_bias``, ``dense_kernel``, ``dense_bias``, ``mlp_<i>_kernel``, ``mlp_<i>_bias``, ``head_kernel``,
``head_bias``, the normalisation ``nav_mean``, ``nav_std`` (and ``lidar_mean``, ``lidar_std`` when the LiDAR
is normalised) and the hyper-parameters in ``meta`` (a JSON string).
"""

from __future__ import annotations

import json

import numpy as np

ACTIVATIONS = {
    "tanh": np.tanh,
    "relu": lambda x: np.maximum(x, 0.0),
    "elu": lambda x: np.where(x > 0, x, np.expm1(np.minimum(x, 0.0))),
}


def load(path: str) -> dict:
    """The weights of ``policy.npz`` as float32 arrays, plus ``meta`` (a dict)."""
    with np.load(path) as data:
        weights = {k: data[k].astype(np.float32) for k in data.files if k != "meta"}
        weights["meta"] = json.loads(str(data["meta"]))
    return weights


def circular_pad(x: np.ndarray, pad: int, wrap_rows: bool) -> np.ndarray:
    """Pad (N, rows, cols, C) by ``pad``: columns (azimuth) wrap around; rows wrap or are zero-padded."""
    x = np.concatenate([x[:, :, -pad:], x, x[:, :, :pad]], axis=2) if pad else x
    if pad and wrap_rows:
        return np.concatenate([x[:, -pad:], x, x[:, :pad]], axis=1)
    return np.pad(x, ((0, 0), (pad, pad), (0, 0), (0, 0))) if pad else x


def conv(x: np.ndarray, kernel: np.ndarray, bias: np.ndarray, stride: int) -> np.ndarray:
    """VALID convolution of (N, H, W, C_in) with a (k, k, C_in, C_out) kernel, as a sum of strided taps."""
    k = kernel.shape[0]
    rows = (x.shape[1] - k) // stride + 1
    cols = (x.shape[2] - k) // stride + 1
    out = np.broadcast_to(bias, (x.shape[0], rows, cols, bias.shape[0])).astype(np.float32)
    for i in range(k):
        for j in range(k):
            tap = x[:, i : i + stride * (rows - 1) + 1 : stride, j : j + stride * (cols - 1) + 1 : stride, :]
            out = out + tap @ kernel[i, j]
    return out


def act(weights: dict, lidar: np.ndarray, nav: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(action (N, action dim) in [-1, 1], its physical meaning (N, action dim))`` for a batch of observations:
    ``offset_m`` for the offset action, the spherical action's ``waypoint`` (azimuth, elevation [rad], radius [m])."""
    meta = weights["meta"]
    clip = meta["obs_clip"]
    lidar = np.asarray(lidar, np.float32)
    nav = np.asarray(nav, np.float32)
    nav = np.clip((nav - weights["nav_mean"]) / weights["nav_std"], -clip, clip) if "nav_mean" in weights else nav
    if "lidar_mean" in weights:
        lidar = np.clip((lidar - weights["lidar_mean"]) / weights["lidar_std"], -clip, clip)
    x = lidar[..., None]  # NHWC with one channel
    for i in range(meta["conv_layers"]):
        if i > 0:
            x = ACTIVATIONS[meta["conv_activation"]](x)
        x = circular_pad(x, meta["kernel_size"] // 2, meta["wrap_elevation"])
        x = conv(x, weights[f"conv_{i}_kernel"], weights[f"conv_{i}_bias"], meta["stride"])
    x = x.reshape(x.shape[0], -1)  # (rows, cols, channels) order, as Flax flattens
    if "dense_kernel" in weights:
        x = np.maximum(x @ weights["dense_kernel"] + weights["dense_bias"], 0.0)
    x = np.concatenate([x, nav], axis=-1)
    act_fn = ACTIVATIONS[meta["activation"]]
    for i in range(meta["mlp_layers"]):
        x = act_fn(x @ weights[f"mlp_{i}_kernel"] + weights[f"mlp_{i}_bias"])
    action = np.clip(x @ weights["head_kernel"] + weights["head_bias"], -1.0, 1.0).astype(np.float32)
    # the action's physical meaning (offset_m, or the spherical waypoint); older exports: the offset's scale
    scale = np.asarray(meta.get("physical_scale", [meta["action_scale_m"]] * action.shape[-1]), np.float32)
    shift = np.asarray(meta.get("physical_shift", [0.0] * action.shape[-1]), np.float32)
    return action, (action * scale + shift).astype(np.float32)
