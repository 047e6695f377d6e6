"""Building an environment: `make` and `make_params` from a scenario name, spec or mixture and named options.

The options are checked and coerced by `quadjax.env.options` (one message per bad field, before anything is
traced); ranges by `EnvParams.validate`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import jax.numpy as jnp
import numpy as np

from quadjax.env.core import ACTION_OPTIONS, OBSERVATION_OPTIONS, EnvParams, QuadEnv
from quadjax.env.options import NESTED, normalize
from quadjax.sim.params import check_range
from quadjax.worlds import perturb as qperturb
from quadjax.worlds import scenarios as qscen

ScenarioArg = str | qscen.ScenarioSpec | Mapping[str, float] | Sequence[str] | Sequence[qscen.ScenarioSpec]


def _specs_from_arg(scenario: ScenarioArg, capacity: int | None) -> tuple[list, list[float], tuple[str, ...]]:
    if isinstance(scenario, qscen.ScenarioSpec):
        return [scenario], [1.0], ("custom",)
    if isinstance(scenario, Sequence) and scenario and all(isinstance(s, qscen.ScenarioSpec) for s in scenario):
        return list(scenario), [1.0] * len(scenario), tuple("custom" for _ in scenario)  # uniform mixture
    if isinstance(scenario, str):
        items = [(scenario, 1.0)]
    elif isinstance(scenario, Mapping):
        items = [(str(k), float(v)) for k, v in scenario.items()]
    else:
        items = [(str(k), 1.0) for k in scenario]
    if not items:
        raise ValueError("scenario: at least one scenario is required")
    names = tuple(n for n, _ in items)
    for n in names:
        if n not in qscen.SCENARIOS:
            raise ValueError(f"scenario: unknown scenario {n!r}; known: {', '.join(qscen.SCENARIOS)}")
    if capacity is None:
        capacity = max(qscen.default_capacity(n) for n in names)
    return [qscen.named_spec(n, capacity) for n in names], [w for _, w in items], names


def make_params(scenario: ScenarioArg = "train", **overrides: Any) -> EnvParams:
    """Validated `EnvParams` for a scenario (name, spec, list of names or of specs, {name: weight} mixture).

    Overrides: any scalar field of `EnvParams` (e.g. ``lookahead_m=3``), ``quad={...}``, ``gains={...}``,
    ``reward={...}`` (fields of the nested dataclasses), ``max_obstacles`` (obstacle capacity, static) and
    ``start_noise_m`` (replaces every scenario's start noise) and ``perturb={...}`` (`quadjax.worlds.perturb`
    ranges, e.g. ``perturb={"lidar_noise_m": (0, 0.5), "wind_mps": 3}``). Unknown names raise `ValueError`.
    """
    overrides = normalize(overrides)  # names and kinds checked, values coerced to the defaults' types
    capacity = overrides.pop("max_obstacles", None)
    if capacity is not None:
        if not isinstance(capacity, int) or capacity < qscen.RANDOM_SLOTS + 1 or capacity > 4096:
            raise ValueError(f"max_obstacles = {capacity!r}: allowed integers in [{qscen.RANDOM_SLOTS + 1}, 4096]")
    specs, weights, _ = _specs_from_arg(scenario, capacity)
    if capacity is not None:
        for s in specs:
            if s.obstacle_capacity != capacity:
                raise ValueError(f"max_obstacles = {capacity} does not match the scenario's capacity")
    perturb = qperturb.from_dict(overrides.pop("perturb", None))
    noise = overrides.pop("start_noise_m", None)
    if noise is not None:
        check_range("EnvParams", "start_noise_m", noise, 0.0, 1000.0)
        specs = [s.replace(start_noise_m=jnp.asarray(noise, jnp.float32)) for s in specs]
    nested = {name: cls(**overrides.pop(name, {})) for name, cls in NESTED.items()}
    w = np.asarray(weights, np.float64)
    if np.any(~np.isfinite(w)) or np.any(w < 0) or w.sum() <= 0:
        raise ValueError(f"scenario weights {weights} must be finite, >= 0 and not all zero")
    params = EnvParams(
        scenarios=qscen.stack_specs(specs),
        scenario_weights=jnp.asarray(w / w.sum(), jnp.float32),
        **nested,
        **overrides,
        perturb=perturb,
    )
    return params.validate()


def observation_options(env_overrides: Any) -> dict[str, Any]:
    """The `OBSERVATION_OPTIONS` and `ACTION_OPTIONS` among a training config's ``env_overrides``: what an
    evaluation env needs so that a policy trained with them observes what it was trained on (e.g. its LiDAR
    history) and its actions mean what they meant in training (e.g. the spherical waypoint)."""
    options = env_overrides.overrides() if hasattr(env_overrides, "overrides") else env_overrides  # EnvConfig
    return {k: options[k] for k in (*OBSERVATION_OPTIONS, *ACTION_OPTIONS) if k in options}


def make(scenario: ScenarioArg = "train", **overrides: Any) -> QuadEnv:
    """Environment with validated default params for ``scenario`` (see `make_params`)."""
    params = make_params(scenario, **overrides)
    _, _, names = _specs_from_arg(scenario, params.scenarios.obstacle_capacity)
    return QuadEnv(params, names)
