"""Export a trained policy's deterministic actor for a flight computer: ONNX, or NumPy weights + forward file.

    python -m quadjax.export default --format onnx --out policy.onnx       # the shipped policy
    python -m quadjax.export swarm --format onnx --out swarm.onnx          # another shipped one, by name
    python -m quadjax.export runs/x --format numpy --out policy_np/        # policy.npz + policy_numpy.py

What is exported is the actor the evaluation flies (`quadjax.training.ppo.make_policy_apply`, deterministic): the
observation normalisation with the run's statistics, the LiDAR encoder (thesis Figure 3.3: circular-padded
strided convolutions, optional dense layer), the actor MLP, the Gaussian's mean clipped to [-1, 1], and the
action scaling to metres (eq 3.26-3.27). The critic and the log-std stay behind. Inputs and outputs (names,
shapes, units, frames) are documented in the ONNX graph itself and in `quadjax.export.numpy_policy`; what the flight
computer must compute is in ``docs/how-to/export.md``.

The ONNX graph is built directly from the weights with the ONNX project's own ``onnx.helper`` API (opset 17),
node for node the NumPy reference of `quadjax.export.numpy_policy`, rather than traced with jax2onnx: the network is
eight kinds of operations, so a direct build keeps the graph readable (named nodes, no tracing artefacts) and the
export's dependencies at ``onnx`` alone (jax2onnx 0.13, the newest that resolves against this project's pins,
brings 27 further packages: equinox, orbax-export, huggingface_hub, netron, ...). The price is that only the
thesis's CNN encoder (``encoder: cnn``) exports; another architecture gives an `ExportError` naming it.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path
from typing import Any

import numpy as np

from quadjax.env.spaces import NAV_FIELDS, OBSERVATION_SPACE

FORMATS = ("onnx", "numpy")
EXPORT_ACTIVATIONS = ("tanh", "relu", "elu")  # what both the ONNX graph and the NumPy reference implement
OPSET = 17
NUMPY_FORWARD_FILE = "policy_numpy.py"
NUMPY_WEIGHTS_FILE = "policy.npz"

LIDAR_DOC = ("LiDAR closeness 1 - d/d_max in [0, 1] (thesis eq 3.30), body frame; rows = elevations -90..+90 deg, "
             "columns = azimuths -180 + 24 k deg; batch first")
NAV_DOC = ("navigation vector (thesis eq 3.28-3.29), raw (the graph normalises it): "
           + ", ".join(f"{name} ({n})" for name, n in NAV_FIELDS)
           + "; attitude (roll, pitch, yaw) / pi, unit vectors n and b of the path at the lookahead point in the "
             "body frame, vector to the lookahead point in the body frame [m]")
ACTION_DOC = ("deterministic action in [-1, 1] (the Gaussian's mean, clipped): (c_n, c_b) / action_scale_m for the "
              "thesis's offset action; (azimuth / pi, elevation / (pi / 2), 2 radius / waypoint_radius_m - 1) for "
              "the spherical one")


class ExportError(ValueError):
    """A policy that cannot be exported (architecture or activation the exporters do not implement)."""


def actor_weights(source: str | Path) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """``(arrays, meta)`` of the deterministic actor of ``source`` (a run directory, checkpoint or policy
    file, or the name of a shipped policy: ``default``, ``spherical_wind``, ``spherical``, ``offset``, ``swarm``),
    in the layout `quadjax.export.numpy_policy` reads."""
    from quadjax.policies import shipped_policy_path
    from quadjax.training.checkpoint import load_policy
    from quadjax.training.task import make_env

    path = shipped_policy_path(str(source)) or Path(source)
    loaded = load_policy(path)  # CheckpointError for a missing or unreadable file
    config = loaded.config
    if config.encoder != "cnn":
        raise ExportError(f"{source}: encoder {config.encoder!r} cannot be exported (only the thesis's 'cnn')")
    for option, off, what in (("lidar_history", 1, "history"), ("lidar_memory", 0, "memory")):
        if config.env_overrides.get(option, off) != off:
            raise ExportError(f"{source}: a policy with a LiDAR {what} ({option} = {config.env_overrides.get(option)}) "
                              "cannot be exported (only the thesis's one scan)")
    from quadjax.registry import ACTIONS, resolve

    kind_name = config.env_overrides.get("action", "offset")
    kind = resolve(ACTIONS, kind_name, "action")
    if not hasattr(kind, "physical"):
        raise ExportError(f"{source}: a policy with the {kind_name!r} action cannot be exported (its action kind "
                          "does not declare `physical`, what its action means in physical units)")
    if config.activation not in EXPORT_ACTIVATIONS:
        raise ExportError(f"{source}: activation {config.activation!r} cannot be exported "
                          f"(one of {EXPORT_ACTIVATIONS})")
    params = loaded.params["params"]
    encoder = params["encoder" if config.share_encoder else "actor_encoder"]
    arrays: dict[str, np.ndarray] = {}
    conv_layers = 0
    while f"conv_{conv_layers}" in encoder:
        layer = encoder[f"conv_{conv_layers}"]
        arrays[f"conv_{conv_layers}_kernel"] = np.asarray(layer["kernel"], np.float32)
        arrays[f"conv_{conv_layers}_bias"] = np.asarray(layer["bias"], np.float32)
        conv_layers += 1
    if conv_layers != len(config.conv_features):
        raise ExportError(f"{source}: the checkpoint's encoder does not match its config (was it edited?)")
    if "dense" in encoder:
        arrays["dense_kernel"] = np.asarray(encoder["dense"]["kernel"], np.float32)
        arrays["dense_bias"] = np.asarray(encoder["dense"]["bias"], np.float32)
    actor = params["actor"]
    mlp_layers = len(config.actor_hidden)
    for i in range(mlp_layers):
        arrays[f"mlp_{i}_kernel"] = np.asarray(actor[f"hidden_{i}"]["kernel"], np.float32)
        arrays[f"mlp_{i}_bias"] = np.asarray(actor[f"hidden_{i}"]["bias"], np.float32)
    arrays["head_kernel"] = np.asarray(actor["head"]["kernel"], np.float32)
    arrays["head_bias"] = np.asarray(actor["head"]["bias"], np.float32)
    normalised = {"none": (), "nav": ("nav",), "all": tuple(OBSERVATION_SPACE)}[config.obs_norm]
    for key in normalised:
        arrays[f"{key}_mean"] = np.asarray(loaded.obs_norm.mean[key], np.float32)
        # the same float32 arithmetic as quadjax.training.normalization.normalize_obs: sqrt(var + 1e-8)
        arrays[f"{key}_std"] = np.sqrt(np.asarray(loaded.obs_norm.var[key], np.float32) + np.float32(1e-8))
    env_params = make_env(config).default_params
    if config.swarm:  # a swarm's params stack one world per row; every agent flies the same env params
        import jax

        swarm_params = jax.tree.map(lambda x: x[0], env_params)
        env_params = swarm_params.env
    scale, shift, physical_name, physical_doc = kind.physical(env_params)
    if not len(scale) == len(shift) == kind.dim:
        raise ExportError(f"{source}: the {kind_name!r} action's `physical` has {len(scale)} scales and {len(shift)} "
                          f"shifts for a {kind.dim}-D action")
    meta = {
        "source": str(source),  # as given on the command line ("default": the shipped policy)
        "conv_layers": conv_layers,
        "kernel_size": config.conv_kernel,
        "stride": config.conv_stride,
        "wrap_elevation": bool(config.wrap_elevation),
        "conv_activation": "relu",  # quadjax.agents.networks.LidarEncoder's default (not a config field)
        "mlp_layers": mlp_layers,
        "activation": config.activation,
        "obs_clip": float(config.obs_clip),
        "action_scale_m": float(env_params.action_scale_m),
        "lookahead_m": float(env_params.lookahead_m),
        "lidar_range_m": float(env_params.lidar_range_m),
        "lidar_shape": list(OBSERVATION_SPACE["lidar"].shape),
        "nav_dim": OBSERVATION_SPACE["nav"].shape[0],
        "action_dim": kind.dim,
        "action": kind_name,  # the action kind (quadjax.registry.ACTIONS)
        "physical_name": physical_name,  # the second output: action * physical_scale + physical_shift
        "physical_scale": list(scale),
        "physical_shift": list(shift),
        "physical_doc": physical_doc,
    }
    if config.swarm:  # how the policy was trained to see the others (quadjax.swarm.perception)
        meta["swarm"] = {"num_agents": int(config.swarm["num_agents"]),
                         "agent_bubble_m": float(swarm_params.agent_bubble_m),
                         "agent_radius_m": float(swarm_params.agent_radius_m)}
    return arrays, meta


# ---------------------------------------------------------------------------------------------------------
def write_numpy(arrays: dict[str, np.ndarray], meta: dict[str, Any], out_dir: str | Path) -> list[Path]:
    """``out_dir/policy.npz`` (weights + meta) and ``out_dir/policy_numpy.py`` (the NumPy-only forward)."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    weights = out_dir / NUMPY_WEIGHTS_FILE
    np.savez(weights, meta=np.asarray(json.dumps(meta)), **arrays)
    forward = out_dir / NUMPY_FORWARD_FILE
    shutil.copyfile(Path(__file__).with_name("numpy_policy.py"), forward)
    return [weights, forward]


def build_onnx(arrays: dict[str, np.ndarray], meta: dict[str, Any]):
    """The actor as an ``onnx.ModelProto``: inputs ``lidar`` (N, rows, cols), ``nav`` (N, 12); outputs
    ``action`` (N, action dim) in [-1, 1] and its physical meaning (the offset action: ``offset_m`` (N, 2) [m];
    the spherical one: ``waypoint`` (N, 3), azimuth, elevation [rad], radius [m]). Node for node
    `quadjax.export.numpy_policy.act`."""
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    nodes: list = []
    # every array is an initializer under its own name, except the conv kernels (added transposed to OIHW below)
    inits: list = [numpy_helper.from_array(v, name=k) for k, v in arrays.items()
                   if not (k.startswith("conv_") and k.endswith("_kernel"))]

    def const(name: str, value) -> str:
        inits.append(numpy_helper.from_array(np.asarray(value), name=name))
        return name

    def node(op: str, inputs: list[str], output: str, **attrs) -> str:
        nodes.append(helper.make_node(op, inputs, [output], name=output, **attrs))
        return output

    def activation(kind: str, x: str, name: str) -> str:
        op = {"tanh": "Tanh", "relu": "Relu", "elu": "Elu"}[kind]
        return node(op, [x], name)

    clip = meta["obs_clip"]
    lo, hi = const("obs_clip_lo", np.float32(-clip)), const("obs_clip_hi", np.float32(clip))
    nav = "nav"
    if "nav_mean" in arrays:
        nav = node("Clip", [node("Div", [node("Sub", ["nav", "nav_mean"], "nav_centred"), "nav_std"],
                                 "nav_scaled"), lo, hi], "nav_normalised")
    lidar = "lidar"
    if "lidar_mean" in arrays:
        lidar = node("Clip", [node("Div", [node("Sub", ["lidar", "lidar_mean"], "lidar_centred"), "lidar_std"],
                                   "lidar_scaled"), lo, hi], "lidar_normalised")
    x = node("Unsqueeze", [lidar, const("axis_1", np.asarray([1], np.int64))], "lidar_nchw")
    pad = meta["kernel_size"] // 2
    big = np.iinfo(np.int64).max

    def wrap(x: str, axis: int, name: str) -> str:  # circular padding along one axis by Slice + Concat
        ax = const(f"{name}_axis", np.asarray([axis], np.int64))
        tail = node("Slice", [x, const(f"{name}_tail_start", np.asarray([-pad], np.int64)),
                              const(f"{name}_tail_end", np.asarray([big], np.int64)), ax], f"{name}_tail")
        head = node("Slice", [x, const(f"{name}_head_start", np.asarray([0], np.int64)),
                              const(f"{name}_head_end", np.asarray([pad], np.int64)), ax], f"{name}_head")
        return node("Concat", [tail, x, head], name, axis=axis)

    for i in range(meta["conv_layers"]):
        if i > 0:
            x = activation(meta["conv_activation"], x, f"conv_{i}_input")
        if pad:
            x = wrap(x, 3, f"conv_{i}_pad_cols")
            if meta["wrap_elevation"]:
                x = wrap(x, 2, f"conv_{i}_pad_rows")
            else:
                x = node("Pad", [x, const(f"conv_{i}_row_pads", np.asarray([0, 0, pad, 0, 0, 0, pad, 0], np.int64))],
                         f"conv_{i}_pad_rows")
        kernel = arrays[f"conv_{i}_kernel"].transpose(3, 2, 0, 1)  # (k, k, C_in, C_out) -> OIHW
        x = node("Conv", [x, const(f"conv_{i}_weight", np.ascontiguousarray(kernel)), f"conv_{i}_bias"],
                 f"conv_{i}", strides=[meta["stride"]] * 2)
    x = node("Transpose", [x], "conv_nhwc", perm=[0, 2, 3, 1])  # flatten in Flax's (rows, cols, C) order
    x = node("Flatten", [x], "lidar_flat", axis=1)
    if "dense_kernel" in arrays:
        x = node("Relu", [node("Add", [node("MatMul", [x, "dense_kernel"], "dense_matmul"), "dense_bias"],
                               "dense_pre")], "lidar_features")
    x = node("Concat", [x, nav], "actor_input", axis=1)
    for i in range(meta["mlp_layers"]):
        x = activation(meta["activation"], node("Add", [node("MatMul", [x, f"mlp_{i}_kernel"], f"mlp_{i}_matmul"),
                                                        f"mlp_{i}_bias"], f"mlp_{i}_pre"), f"mlp_{i}")
    mean = node("Add", [node("MatMul", [x, "head_kernel"], "head_matmul"), "head_bias"], "action_mean")
    action = node("Clip", [mean, const("action_lo", np.float32(-1.0)), const("action_hi", np.float32(1.0))],
                  "action")
    name = meta["physical_name"]
    scaled = node("Mul", [action, const("physical_scale", np.asarray(meta["physical_scale"], np.float32))],
                  name if not any(meta["physical_shift"]) else "action_scaled")
    if any(meta["physical_shift"]):
        node("Add", [scaled, const("physical_shift", np.asarray(meta["physical_shift"], np.float32))], name)

    rows, cols = meta["lidar_shape"]
    inputs = [
        helper.make_tensor_value_info("lidar", TensorProto.FLOAT, ["N", rows, cols], LIDAR_DOC),
        helper.make_tensor_value_info("nav", TensorProto.FLOAT, ["N", meta["nav_dim"]], NAV_DOC),
    ]
    outputs = [
        helper.make_tensor_value_info("action", TensorProto.FLOAT, ["N", meta["action_dim"]], ACTION_DOC),
        helper.make_tensor_value_info(name, TensorProto.FLOAT, ["N", meta["action_dim"]], meta["physical_doc"]),
    ]
    graph = helper.make_graph(nodes, "quadjax_actor", inputs, outputs, inits,
                              doc_string="quadjax deterministic actor (thesis 3.3.3); see docs/how-to/export.md")
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", OPSET)], producer_name="quadjax",
                              doc_string=__doc__.split("\n\n")[0])
    model.ir_version = 8  # readable by every onnxruntime since 1.10
    for k, v in meta.items():
        model.metadata_props.add(key=k, value=json.dumps(v))
    onnx.checker.check_model(model, full_check=True)
    return model


def write_onnx(arrays: dict[str, np.ndarray], meta: dict[str, Any], out: str | Path) -> list[Path]:
    from quadjax.training.checkpoint import atomic_write_bytes

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(out, build_onnx(arrays, meta).SerializeToString())
    return [out]


def export(source: str | Path, fmt: str, out: str | Path) -> list[Path]:
    """Export ``source``'s actor in ``fmt`` ("onnx": the file ``out``; "numpy": the directory ``out``)."""
    if fmt not in FORMATS:
        raise ExportError(f"--format {fmt!r}: must be one of {FORMATS}")
    if fmt == "onnx":
        try:
            import onnx  # noqa: F401
        except ImportError:
            raise ExportError("--format onnx needs the 'onnx' package: pip install 'quadjax[export]'") from None
    arrays, meta = actor_weights(source)
    return write_onnx(arrays, meta, out) if fmt == "onnx" else write_numpy(arrays, meta, out)


# ---------------------------------------------------------------------------------------------------------
def fly_host_policy(env, act, key, num_episodes: int, params=None, max_steps: int | None = None) -> dict:
    """Fly ``num_episodes`` episodes with a host-side policy ``act(lidar, nav) -> actions`` (NumPy arrays in
    and out, e.g. an onnxruntime session), one call per agent step, as a flight computer would: the simulator
    (jitted, no auto-reset) is the only JAX in the loop. Returns per-episode ``success``, ``collision``,
    ``steps`` (NumPy arrays) and the final ``position`` (N, 3)."""
    import jax
    import jax.numpy as jnp

    from quadjax.evaluation.episodes import episode_step_limit

    params = env.default_params if params is None else params
    limit = int(episode_step_limit(params)) if max_steps is None else max_steps
    reset = jax.jit(jax.vmap(env.reset_env, in_axes=(0, None)))
    step = jax.jit(jax.vmap(env.step_env, in_axes=(0, 0, 0, None)))
    k_reset, key = jax.random.split(key)
    obs, state = reset(jax.random.split(k_reset, num_episodes), params)
    done = np.zeros(num_episodes, bool)
    success = np.zeros(num_episodes, bool)
    collision = np.zeros(num_episodes, bool)
    steps = np.zeros(num_episodes, np.int64)
    position = np.zeros((num_episodes, 3))
    for _ in range(limit):
        action = np.asarray(act(np.asarray(obs["lidar"]), np.asarray(obs["nav"])), np.float32)
        key, k = jax.random.split(key)
        obs, state, _, term, trunc, info = step(jax.random.split(k, num_episodes), state, jnp.asarray(action), params)
        ended = np.asarray(term | trunc) & ~done
        success |= ended & np.asarray(info["success"])
        collision |= ended & np.asarray(info["collision"])
        if ended.any():  # the positions cross to the host only when an episode ends
            position[ended] = np.asarray(state.quad[:, 0:3])[ended]
        steps += ~done
        done |= ended
        if done.all():
            break
    position[~done] = np.asarray(state.quad[:, 0:3])[~done]
    return {"success": success, "collision": collision, "steps": steps, "position": position}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m quadjax.export", description=__doc__.splitlines()[0])
    p.add_argument("policy", help="run directory, checkpoint or policy file, or a shipped policy: 'default', "
                   "'spherical_wind', 'spherical', 'offset', 'swarm'")
    p.add_argument("--format", choices=FORMATS, default="onnx")
    p.add_argument("--out", required=True, help="onnx: the .onnx file; numpy: a directory")
    a = p.parse_args(argv)
    from quadjax.training.checkpoint import CheckpointError

    try:
        paths = export(a.policy, a.format, a.out)
    except (ExportError, CheckpointError) as err:
        print(f"quadjax.export.writer: error: {err}", file=sys.stderr)
        return 2
    for path in paths:
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
