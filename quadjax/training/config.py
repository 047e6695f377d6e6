"""Typed training configuration: `TrainConfig`, YAML files and command-line overrides.

Defaults are the thesis's (Table 3.3, section 3.3.3, ERRATA "Training budget"), except where a field notes
otherwise. Every value is checked on the host by `TrainConfig.validate()` -- unknown fields, wrong types and
out-of-range values raise `ConfigError` naming each offending field -- before anything is traced or compiled.
Values are coerced and checked with `quadjax.runtime.fields`, the rules the environment options
(`quadjax.env.options`) and the perturbation ranges (`quadjax.worlds.perturb`) use too; `validate` runs one
group of checks per concern (sizes, distillation, PPO, network, scenario).

Budgets count *agent* steps (one action = 10 simulation steps): the thesis's 65,000,000 simulation steps are
``total_steps: 6_500_000``.

Command line (see `parse_train_args`): every field is a flag with dashes (``--num-envs 64``,
``--learning-rate 3e-4``, ``--actor-hidden 256,128``, ``--scenario expert`` or
``--scenario "{beginner: 1, expert: 3}"``, ``--env-overrides "{max_sim_steps: 3000}"``), applied on top of
``--config FILE`` (default ``configs/default.yaml`` when present), plus ``--out RUN_DIR`` and
``--resume RUN_DIR``.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from quadjax import registry
from quadjax.errors import ConfigError
from quadjax.runtime import fields

if TYPE_CHECKING:
    from quadjax.env.options import EnvConfig

Scenario = str | dict[str, float]
#: ``--logger``: metrics.jsonl only, or TensorBoard event files beside it (`quadjax.training.tensorboard`).
LOGGERS = ("jsonl", "tensorboard")

LR_SCHEDULES = ("constant", "linear")
OBS_NORM_MODES = ("none", "nav", "all")

#: Fields that may differ between a run and its resumption (they do not change the computation).
RUN_CONTROL_FIELDS = ("total_steps", "updates_per_chunk", "checkpoint_every", "eval_every", "eval_episodes")


def _env_config_class() -> type:
    from quadjax.env.options import EnvConfig  # imports the env (JAX): only once a config is built

    return EnvConfig


def _env_config(value: Any) -> EnvConfig:
    """``value`` (None, a mapping or an `EnvConfig`) as a checked `quadjax.env.options.EnvConfig`."""
    cls = _env_config_class()
    return value if isinstance(value, cls) else cls.from_mapping(value)


@dataclasses.dataclass(frozen=True)
class TrainConfig:
    """Everything that defines a training run. Frozen and hashable (tuples, no lists)."""

    # --- run ---------------------------------------------------------------------------------------------
    seed: int = 0
    total_steps: int = 6_500_000  # agent steps (thesis: 65 M simulation steps)

    # --- environment -------------------------------------------------------------------------------------
    scenario: Scenario = "train"  # a scenario name, or {name: weight} for a mixture of scenarios
    # environment options (`quadjax.env.options.EnvConfig`, typed; YAML: a mapping of EnvParams fields, e.g.
    # {action: spherical, reward: {progress_per_m: 50}}); a mapping given here is checked and converted
    env_overrides: EnvConfig = dataclasses.field(default_factory=lambda: _env_config({}))
    num_envs: int = 8  # N_A, parallel actors (with `swarm`: agents, num_envs / swarm.num_agents worlds of them)
    # A swarm (quadjax.swarm, docs/swarm.md): {num_agents: N, <quadjax.swarm.make options>}; then `scenario` names
    # swarm scenarios (swap, crossing, swap-spheres, or a mixture: whole worlds per scenario) and one shared policy
    # is trained on every agent's experience (quadjax.swarm.batched). Empty: the single-agent env.
    swarm: dict[str, Any] = dataclasses.field(default_factory=dict)

    # --- PPO (Table 3.3, ERRATA) -------------------------------------------------------------------------
    num_steps: int = 1024  # T, rollout steps per env per update
    num_epochs: int = 4  # K
    num_minibatches: int = 4  # N_MB
    learning_rate: float = 2.5e-4  # mu
    lr_schedule: str = "constant"  # SB3 default; "linear" anneals to 0 over the run
    adam_eps: float = 1e-5  # SB3's Adam epsilon for PPO
    gamma: float = 0.99
    gae_lambda: float = 0.95  # lambda_PPO
    clip_eps: float = 0.2  # epsilon
    clip_value_loss: bool = False  # SB3 default: no value clipping
    value_clip_eps: float = 0.2  # used only with clip_value_loss
    vf_coef: float = 0.5  # c_vf
    ent_coef: float = 0.001  # c_ent
    max_grad_norm: float = 0.5  # SB3 default (global-norm clipping)
    normalize_advantages: bool = True  # per minibatch, as SB3
    reward_scale: float = 1.0  # rewards are multiplied by this before GAE (not in the thesis)

    # --- distillation from the privileged planner (quadjax.agents.planner; not in the thesis) -------------------
    bc_coef: float = 0.0  # weight of the behaviour-cloning term at the start (0 and bc_coef_final 0: off)
    bc_coef_final: float = 0.0  # ... annealed linearly to this
    bc_anneal_fraction: float = 1.0  # over this fraction of the updates
    bc_labels: int = 2048  # rollout samples labelled by the teacher per update (random, at visited states)
    bc_label_floor: float = 0.1  # envs are labelled with probability ~ bc_label_floor + max LiDAR closeness
    bc_buffer: int = 0  # DAgger's aggregated dataset: labelled samples kept from earlier updates (0: off)
    bc_buffer_batch: int = 256  # samples of that buffer added to every minibatch's distillation term
    bc_hard_weight: float = 0.0  # hard-example weight beta: sample i counts 1 + beta e_i / e_mean (0: plain mean)
    bc_teacher: str = "local"  # planner preset of the teacher: a quadjax.agents.planner.TEACHERS key
    # Multiple-choice distillation: the teacher labels each sample with its acceptable detours, one per quadrant
    # (quadjax.agents.planner.plan_corner_actions; needs a teacher with corner_tolerance_m > 0, e.g. "quadrant"),
    # and the
    # student is regressed on the nearest (quadjax.training.losses.distillation_sums). False: the one plan, plain MSE.
    bc_candidates: bool = False

    # --- observation normalisation (not in the thesis; statistics live in the train state/checkpoint) ---
    obs_norm: str = "nav"  # "none", "nav" (navigation values only) or "all" (also the LiDAR image)
    obs_clip: float = 10.0  # normalised values are clipped to [-obs_clip, obs_clip]

    # --- network (thesis 3.3.3, Table 3.5, ERRATA) -------------------------------------------------------
    encoder: str = "cnn"  # LiDAR encoder by name (quadjax.registry.ENCODERS): "cnn" (thesis), "pointnet" (5.2)
    encoder_options: dict[str, Any] = dataclasses.field(default_factory=dict)  # the encoder's own fields
    conv_features: tuple[int, ...] = (1,)  # output channels per conv layer
    conv_kernel: int = 5
    conv_stride: int = 2
    wrap_elevation: bool = True  # circular padding also across rows (PyTorch "circular")
    encoder_features: int = 32  # Linear(64 -> 32) + ReLU after the conv; 0 = none
    share_encoder: bool = True  # SB3 default: actor and critic share the LiDAR features
    actor_hidden: tuple[int, ...] = (128, 64, 32)
    critic_hidden: tuple[int, ...] = (128, 64, 32)
    activation: str = "tanh"
    log_std_init: float = 0.0
    # start from a trained policy's weights and observation statistics: a policy file, checkpoint, run directory
    # or a policy shipped in the package (its directory name in quadjax/policies, e.g. "default"); its network
    # must be this config's. Empty: a fresh network.
    init_policy: str = ""

    # --- train.py ----------------------------------------------------------------------------------------
    updates_per_chunk: int = 1  # updates per compiled call between progress/log/checkpoint points
    checkpoint_every: int = 10  # updates between checkpoints (0: only at the end and on Ctrl-C)
    eval_every: int = 0  # updates between deterministic-policy evaluations (0: never)
    eval_episodes: int = 16  # episodes per evaluation, in the training scenario(s)

    # ------------------------------------------------------------------------------------------------------
    @property
    def batch_size(self) -> int:
        """Agent steps per update, num_envs * num_steps."""
        return self.num_envs * self.num_steps

    @property
    def minibatch_size(self) -> int:
        return self.batch_size // self.num_minibatches

    @property
    def bc_envs_per_step(self) -> int:
        """Envs labelled by the teacher at each rollout step: ceil(bc_labels / num_steps), at most num_envs."""
        return min(-(-self.bc_labels // self.num_steps), self.num_envs)

    @property
    def num_updates(self) -> int:
        """PPO updates in the run: total_steps // batch_size (the budget is rounded down)."""
        return self.total_steps // self.batch_size

    def __post_init__(self) -> None:
        if not isinstance(self.env_overrides, _env_config_class()):
            try:
                object.__setattr__(self, "env_overrides", _env_config(self.env_overrides))
            except (TypeError, ValueError) as err:
                raise ConfigError(f"env_overrides: {err}") from None

    def replace(self, **changes: Any) -> TrainConfig:
        """A copy with ``changes`` applied, coerced and validated."""
        return from_dict({**to_dict(self), **changes})

    def validate(self) -> TrainConfig:
        """Check every field; raise `ConfigError` listing all problems. Returns self."""
        problems = fields.Problems(self)
        self._check_sizes(problems)
        self._check_distillation(problems)
        self._check_ppo(problems)
        self._check_network(problems)
        self._check_scenario(problems)
        self._check_swarm(problems)
        problems.finite(*FINITE_FIELDS)
        problems.raise_any("invalid training config")
        return self

    def _check_sizes(self, p: fields.Problems) -> None:
        """The seed, the batch (envs, steps, epochs, minibatches) and the run-control counts."""
        p.within("seed", 0, 10_000, high_inclusive=False, note="(evaluation seeds start at 10000)")
        for name in ("num_envs", "num_steps", "num_epochs", "num_minibatches", "updates_per_chunk"):
            p.at_least(name, 1)
        p.at_least("checkpoint_every", 0, note="(0: only at the end)")
        p.at_least("eval_every", 0, note="(0: no evaluation during training)")
        p.within("eval_episodes", 1, 4096)
        if self.num_envs >= 1 and self.num_steps >= 1:
            p.need(self.total_steps >= self.batch_size, "total_steps",
                   f"must be >= num_envs * num_steps = {self.batch_size} (one update)")
            if self.num_minibatches >= 1:
                p.need(self.batch_size % self.num_minibatches == 0, "num_minibatches",
                       f"must divide num_envs * num_steps = {self.batch_size}")

    def _check_distillation(self, p: fields.Problems) -> None:
        """Distillation from the privileged planner: coefficients, labels, the DAgger buffer, the teacher, and an
        action kind the planner can label."""
        p.within("bc_coef", 0.0, 1000.0)
        p.within("bc_coef_final", 0.0, 1000.0)
        p.within("bc_anneal_fraction", 0.0, 1.0, low_inclusive=False)
        p.within("bc_labels", 1, 1_000_000)
        p.within("bc_label_floor", 0.0, 1000.0, low_inclusive=False)
        if self.num_steps >= 1 and self.num_envs >= 1:
            per_update = self.bc_envs_per_step * self.num_steps
            p.need(self.bc_buffer == 0 or per_update <= self.bc_buffer <= 10_000_000, "bc_buffer",
                   f"must be 0 (off) or in [{per_update}, 10000000]: at least the labels of one update "
                   f"(ceil(bc_labels / num_steps) * num_steps)")
        p.within("bc_buffer_batch", 1, 1_000_000)
        p.within("bc_hard_weight", 0.0, 100.0)
        from quadjax.agents.planner import TEACHERS  # the one list of teacher presets

        p.one_of("bc_teacher", TEACHERS)
        if self.bc_candidates and self.bc_teacher in TEACHERS:
            p.need(TEACHERS[self.bc_teacher].has_corner_set, "bc_candidates",
                   "needs a quadrant teacher (bc_teacher with corner_tolerance_m > 0, the bottleneck objective and "
                   f"no escape), e.g. 'quadrant'; bc_teacher is {self.bc_teacher!r}")
        action = self.env_overrides.get("action", "offset")
        if (self.bc_coef > 0.0 or self.bc_coef_final > 0.0) and action in registry.ACTIONS:
            p.need(hasattr(registry.resolve(registry.ACTIONS, action, "action"), "toward"), "bc_coef",
                   f"must be 0 (with bc_coef_final) with env_overrides.action = {action!r}: the planner labels an "
                   "action kind through its `toward` (the action toward a displaced lookahead point), which this "
                   "kind does not define")

    def _check_ppo(self, p: fields.Problems) -> None:
        """The optimiser, the PPO losses, and observation normalisation."""
        p.within("learning_rate", 0.0, 1.0, low_inclusive=False)
        p.one_of("lr_schedule", LR_SCHEDULES)
        p.within("adam_eps", 0.0, 1.0, low_inclusive=False)
        p.within("gamma", 0.0, 1.0)
        p.within("gae_lambda", 0.0, 1.0)
        p.within("clip_eps", 0.0, 1.0, low_inclusive=False, high_inclusive=False)
        p.at_least("value_clip_eps", 0.0, strict=True)
        p.at_least("vf_coef", 0.0)
        p.at_least("ent_coef", 0.0)
        p.at_least("max_grad_norm", 0.0, strict=True)
        p.at_least("reward_scale", 0.0, strict=True)
        p.one_of("obs_norm", OBS_NORM_MODES)
        p.at_least("obs_clip", 0.0, strict=True)

    def _check_network(self, p: fields.Problems) -> None:
        """The LiDAR encoder (and the observation it needs), the actor and critic widths, the activation."""
        p.need(len(self.conv_features) >= 1 and all(c >= 1 for c in self.conv_features), "conv_features",
               "needs at least one layer, each with >= 1 channel")
        p.need(self.conv_kernel >= 1 and self.conv_kernel % 2 == 1, "conv_kernel", "must be odd and >= 1")
        p.within("conv_stride", 1, 15)
        p.at_least("encoder_features", 0, note="(0: no dense layer)")
        p.one_of("encoder", registry.ENCODERS)
        if self.encoder in registry.ENCODERS and self.encoder_options:
            p.names("encoder_options", self.encoder_options,
                    registry.option_names(registry.resolve(registry.ENCODERS, self.encoder)), "option",
                    detail=f" for encoder {self.encoder!r}", sort=False)
        for option, off in (("lidar_history", 1), ("lidar_memory", 0)):  # what puts "lidar_past" in the obs
            value = self.env_overrides.get(option, off)
            p.need(value == off or self.encoder == "cnn", "encoder",
                   f"must be 'cnn' with env_overrides.{option} = {value} (the other encoders take one scan)")
        for name in ("actor_hidden", "critic_hidden"):
            p.need(all(w >= 1 for w in getattr(self, name)), name, "every width must be >= 1")
        from quadjax.agents.networks import ACTIVATIONS  # the one list of activations

        p.one_of("activation", ACTIVATIONS)
        p.within("log_std_init", -10.0, 5.0)

    def _check_scenario(self, p: fields.Problems) -> None:
        """A scenario name, or a mixture of names with positive weights."""
        if isinstance(self.scenario, str):
            p.need(bool(self.scenario), "scenario", "must be a non-empty scenario name")
        else:
            p.need(bool(self.scenario) and all(isinstance(k, str) and k for k in self.scenario)
                   and all(w > 0 for w in self.scenario.values()),
                   "scenario", "a mixture must map scenario names to positive weights")

    def _check_swarm(self, p: fields.Problems) -> None:
        """The swarm section: its names, num_agents, worlds of whole agents, swarm scenarios, no teacher."""
        if not self.swarm:
            return
        from quadjax.swarm import SCENARIOS, SWARM_OPTIONS
        from quadjax.swarm.core import MAX_AGENTS

        p.names("swarm", self.swarm, ("num_agents", *SWARM_OPTIONS), "option", sort=False)
        n = self.swarm.get("num_agents")
        if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_AGENTS:
            p.need(False, "swarm", f"num_agents must be an integer in [1, {MAX_AGENTS}] (got {n!r})")
            return
        names = [self.scenario] if isinstance(self.scenario, str) else list(self.scenario)
        bad = [s for s in names if s not in SCENARIOS]
        p.need(not bad, "scenario", f"{bad[0] if bad else ''!r} is not a swarm scenario (with swarm: one of "
               f"{', '.join(SCENARIOS)}, or a mixture of them)")
        p.need(self.num_envs % n == 0, "num_envs",
               f"must be a multiple of swarm.num_agents = {n} (num_envs counts agents)")
        p.need(self.num_envs // n >= len(names), "num_envs",
               f"gives {self.num_envs // n} worlds of {n} agents; needs >= {len(names)} "
               "(a world per scenario of the mixture)")
        p.need(self.bc_coef == 0.0 and self.bc_coef_final == 0.0, "bc_coef",
               "must be 0 (with bc_coef_final) with swarm: the swarm trains without a teacher")

    @property
    def num_worlds(self) -> int:
        """With `swarm`: worlds of swarm.num_agents agents (num_envs / num_agents); without, num_envs."""
        return self.num_envs // self.swarm["num_agents"] if self.swarm else self.num_envs

    def __hash__(self) -> int:  # dicts are not hashable; hash their YAML form
        return hash(yaml.safe_dump(to_dict(self), sort_keys=True))


FIELDS: dict[str, dataclasses.Field] = {f.name: f for f in dataclasses.fields(TrainConfig)}
#: The float fields that must also be finite (their range checks let infinity through).
FINITE_FIELDS = ("learning_rate", "adam_eps", "gamma", "gae_lambda", "clip_eps", "value_clip_eps", "vf_coef",
                 "ent_coef", "max_grad_norm", "reward_scale", "obs_clip", "log_std_init", "bc_coef", "bc_coef_final",
                 "bc_anneal_fraction", "bc_label_floor")
_DEFAULTS = fields.defaults(TrainConfig)  # the kinds values are coerced to (not env_overrides, encoder_options, swarm)


# ---------------------------------------------------------------------------------------------------------
# coercion: YAML / CLI values -> typed fields
# ---------------------------------------------------------------------------------------------------------
def _coerce(name: str, value: Any) -> Any:
    """``value`` of field ``name`` as the field's kind (`quadjax.runtime.fields.coerce`, reading text too: PyYAML
    leaves ``1e-5`` a string); `ConfigError` ``"<name> = <value>: expected <kind>"`` otherwise."""
    try:
        if name == "scenario":
            if isinstance(value, str):
                return value
            if isinstance(value, Mapping):
                return {str(k): fields.coerce(f"scenario.{k}", w, 1.0, text=True) for k, w in value.items()}
            raise ValueError(f"scenario = {value!r}: expected a scenario name or a {{name: weight}} mapping")
        if name == "env_overrides":
            if value is not None and not isinstance(value, (Mapping, _env_config_class())):
                raise ValueError(f"env_overrides = {value!r}: expected a mapping of environment options to values")
            try:
                return _env_config(value)
            except (TypeError, ValueError) as err:  # names the option (and the nested field) and what it expects
                raise ConfigError(f"env_overrides: {err}") from None
        if name in ("encoder_options", "swarm"):
            if value is None:
                return {}
            if not isinstance(value, Mapping) or not all(isinstance(k, str) for k in value):
                raise ValueError(f"{name} = {value!r}: expected a mapping of names to values")
            return dict(value)
        return fields.coerce(name, value, _DEFAULTS[name], text=True)
    except ConfigError:
        raise
    except ValueError as err:
        raise ConfigError(str(err)) from None


def from_dict(data: Mapping[str, Any], where: str = "config") -> TrainConfig:
    """Build a validated `TrainConfig` from a mapping; unknown keys raise `ConfigError` naming them."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where}: expected a mapping of field names to values, got {type(data).__name__}")
    try:
        fields.check_names(data, FIELDS, "field", sort=False)
    except ValueError as err:
        raise ConfigError(f"{where}: {err}") from None
    problems, values = [], {}
    for name, value in data.items():
        try:
            values[name] = _coerce(name, value)
        except ConfigError as err:
            problems.append(str(err))
    if problems:
        raise ConfigError(f"{where}: invalid training config:\n  " + "\n  ".join(problems))
    try:
        return TrainConfig(**values).validate()
    except ConfigError as err:
        raise ConfigError(f"{where}: {err}") from None


def to_dict(config: TrainConfig) -> dict[str, Any]:
    """Plain YAML-able dict (tuples become lists)."""
    out = {}
    for name in FIELDS:
        v = getattr(config, name)
        if name == "env_overrides":
            out[name] = v.to_dict()
            continue
        out[name] = list(v) if isinstance(v, tuple) else (dict(v) if isinstance(v, dict) else v)
    return out


def load_yaml(path: str | Path) -> TrainConfig:
    """Load and validate a config file (missing fields take the defaults)."""
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except OSError as err:
        raise ConfigError(f"cannot read config file {path}: {err.strerror}") from None
    except yaml.YAMLError as err:
        raise ConfigError(f"{path}: not valid YAML: {err}") from None
    return from_dict(data, where=str(path))


def save_yaml(config: TrainConfig, path: str | Path) -> None:
    """Write the resolved config (every field) as YAML."""
    Path(path).write_text(yaml.safe_dump(to_dict(config), sort_keys=False, default_flow_style=None))


# ---------------------------------------------------------------------------------------------------------
# command line
# ---------------------------------------------------------------------------------------------------------
def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def add_config_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--config`` and one ``--field-name`` flag per `TrainConfig` field (values parsed as YAML)."""
    parser.add_argument(
        "--config", type=Path, default=None, help="YAML config file (default: configs/default.yaml)"
    )
    group = parser.add_argument_group("config fields (override the file; values are YAML)")
    defaults = TrainConfig()
    for name in FIELDS:
        group.add_argument(_flag(name), dest=name, default=None, metavar="VALUE",
                           help=f"TrainConfig default {getattr(defaults, name)!r}")


def overrides_from_args(args: argparse.Namespace) -> dict[str, Any]:
    """The field values given on the command line, parsed as YAML scalars/collections."""
    out = {}
    for name in FIELDS:
        raw = getattr(args, name, None)
        if raw is None:
            continue
        try:
            value = yaml.safe_load(raw)
        except yaml.YAMLError:
            value = raw
        out[name] = raw if value is None else value
    return out


def default_config_path() -> Path | None:
    """``configs/default.yaml`` next to the package (repository checkout), if it exists."""
    path = Path(__file__).resolve().parents[2] / "configs" / "default.yaml"
    return path if path.exists() else None


def resolve_config(config_path: Path | None, overrides: Mapping[str, Any]) -> TrainConfig:
    """File (or the built-in defaults) plus command-line overrides, validated."""
    base = to_dict(load_yaml(config_path)) if config_path is not None else to_dict(TrainConfig())
    where = f"{config_path} + command line" if config_path is not None else "command line"
    return from_dict({**base, **overrides}, where=where)


@dataclasses.dataclass(frozen=True)
class TrainArgs:
    config: TrainConfig
    run_dir: Path
    resume: bool
    num_seeds: int | None = None  # None: 1 (a resumed run: the run's)
    devices: int | None = None  # None: all devices
    coordinator: str | None = None  # jax.distributed coordinator HOST:PORT
    num_processes: int | None = None
    process_id: int | None = None
    logger: str = "jsonl"  # LOGGERS: metrics.jsonl only, or TensorBoard event files too


def parse_train_args(argv: Sequence[str] | None = None) -> TrainArgs:
    """Parse ``train.py`` arguments. With ``--resume RUN_DIR`` the config is RUN_DIR/config.yaml and only
    the run-control fields (`RUN_CONTROL_FIELDS`) may be overridden."""
    parser = argparse.ArgumentParser(
        prog="train.py",
        description="Train the PPO collision-avoidance agent (thesis 3.3-3.4).",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--out", type=Path, default=None, help="run directory (default: runs/<time-stamp>)")
    parser.add_argument("--resume", type=Path, default=None, metavar="RUN_DIR",
                        help="continue the run in RUN_DIR from its last checkpoint")
    scale = parser.add_argument_group("scaling out (README: Scaling out)")
    scale.add_argument("--num-seeds", type=int, default=None, metavar="K",
                       help="train seeds seed..seed+K-1 vmapped in one program (RUN_DIR/seed_<s>/ each)")
    scale.add_argument("--devices", type=int, default=None, metavar="N",
                       help="shard the env batch over N devices (default: all; num_envs must divide by N)")
    scale.add_argument("--coordinator", default=None, metavar="HOST:PORT",
                       help="jax.distributed coordinator (process 0's address) for a multi-host run")
    scale.add_argument("--num-processes", type=int, default=None, metavar="P", help="processes in all")
    scale.add_argument("--process-id", type=int, default=None, metavar="I", help="this process, 0..P-1")

    parser.add_argument("--logger", choices=LOGGERS, default="jsonl",
                        help="tensorboard: also write TensorBoard event files of every metric (quadjax[tensorboard])")
    add_config_arguments(parser)
    args = parser.parse_args(argv)
    scaling = dict(num_seeds=args.num_seeds, devices=args.devices, coordinator=args.coordinator,
                   num_processes=args.num_processes, process_id=args.process_id, logger=args.logger)
    overrides = overrides_from_args(args)
    try:
        if args.resume is not None:
            if args.out is not None and args.out.resolve() != args.resume.resolve():
                raise ConfigError("--out and --resume name different run directories")
            if args.config is not None:
                raise ConfigError("--config cannot be combined with --resume (the run's config.yaml is used)")
            saved = args.resume / "config.yaml"
            if not saved.exists():
                raise ConfigError(f"--resume {args.resume}: no config.yaml there (not a run directory?)")
            bad = [n for n in overrides if n not in RUN_CONTROL_FIELDS]
            if bad:
                raise ConfigError(
                    f"--resume: cannot change {', '.join(bad)} of an existing run "
                    f"(only {', '.join(RUN_CONTROL_FIELDS)} may be overridden)"
                )
            config = resolve_config(saved, overrides)
            return TrainArgs(config, args.resume, True, **scaling)
        config_path = args.config if args.config is not None else default_config_path()
        config = resolve_config(config_path, overrides)
    except ConfigError as err:
        parser.exit(2, f"{parser.prog}: error: {err}\n")
    run_dir = args.out or Path("runs") / datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    return TrainArgs(config, run_dir, False, **scaling)

