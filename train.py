"""Train the PPO collision-avoidance agent (thesis 3.3-3.4) as one compiled JAX program, in chunks.

    python train.py                                  # configs/default.yaml (~15 min on a 2-core CPU)
    python train.py --num-envs 64 --total-steps 2e6 --scenario expert --out runs/expert
    python train.py --config configs/thesis.yaml     # the thesis's settings and budget
    python train.py --resume runs/expert             # continue from the last checkpoint

RUN_DIR receives ``config.yaml`` (resolved), ``metrics.jsonl`` (one line per PPO update), atomic
``checkpoint.msgpack`` every ``checkpoint_every`` updates, and at the end ``policy.msgpack`` and
``learning_curve.png``. Ctrl-C finishes the running chunk, saves a checkpoint and exits (status 130); a
second Ctrl-C aborts at once (the last checkpoint stays valid). A resumed run is bit-identical to an
uninterrupted one.
"""

from __future__ import annotations

import json
import math
import os
import signal
import sys
import time
from pathlib import Path

import jax

from quadjax import checkpoint as ckpt
from quadjax import ppo
from quadjax.config import ConfigError, TrainConfig, parse_train_args, save_yaml

METRICS_FILE = "metrics.jsonl"
CURVE_FILE = "learning_curve.png"
#: Metric keys that depend on wall-clock time (excluded when comparing runs for determinism).
TIMING_KEYS = ("time_s", "agent_steps_per_s", "sim_steps_per_s", "eval_s")


def enable_compilation_cache() -> None:
    """Persistent XLA cache (``$QUADJAX_JAX_CACHE`` or ``.jax_cache`` next to this file): reruns skip compiling."""
    cache = os.environ.get("QUADJAX_JAX_CACHE", str(Path(__file__).resolve().parent / ".jax_cache"))
    if cache and not jax.config.jax_compilation_cache_dir:
        jax.config.update("jax_compilation_cache_dir", cache)


# ---------------------------------------------------------------------------------------------------------
class Progress:
    """One-line progress bar on stderr (plain text lines when stderr is not a terminal)."""

    def __init__(self, total_updates: int, batch_size: int, stream=sys.stderr):
        self.total, self.batch_size, self.stream = total_updates, batch_size, stream
        self.tty = stream.isatty()
        self.last_print = 0.0
        self.last_eval = None
        self.rate = None

    def update(self, done: int, steps_per_s: float, metrics: dict, final: bool = False) -> None:
        if metrics.get("eval_success_rate") is not None:
            self.last_eval = metrics
        self.rate = steps_per_s if self.rate is None else 0.8 * self.rate + 0.2 * steps_per_s  # smoothed
        now = time.monotonic()
        if not (self.tty or final or now - self.last_print >= 10.0):
            return
        self.last_print = now
        frac = done / max(self.total, 1)
        bar = "#" * int(30 * frac) + "." * (30 - int(30 * frac))
        eta = (self.total - done) * self.batch_size / max(self.rate, 1e-9)
        text = (
            f"[{bar}] {100 * frac:5.1f}%  update {done}/{self.total}  "
            f"{_si(done * self.batch_size)} agent steps  {self.rate:,.0f} steps/s  ETA {_duration(eta)}"
        )
        text += f"  reward/step {metrics.get('reward_mean') or float('nan'):.3f}"
        if self.last_eval is not None:
            e = self.last_eval
            text += f"  eval success {e['eval_success_rate']:.2f} collision {e['eval_collision_rate']:.2f}"
        if self.tty:
            try:
                width = os.get_terminal_size(self.stream.fileno()).columns
            except OSError:
                width = 200
            self.stream.write("\r" + text[: width - 1] + "\033[K")
            if final:
                self.stream.write("\n")
        else:
            self.stream.write(text + "\n")
        self.stream.flush()


def _si(x: float) -> str:
    for unit, div in (("G", 1e9), ("M", 1e6), ("k", 1e3)):
        if abs(x) >= div:
            return f"{x / div:.2f}{unit}"
    return f"{x:.0f}"


def _duration(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    s = int(seconds)
    return f"{s // 3600}h{s % 3600 // 60:02d}m" if s >= 3600 else f"{s // 60}m{s % 60:02d}s"


class StopFlag:
    """SIGINT handler: the first Ctrl-C asks for a clean stop, the second raises KeyboardInterrupt."""

    def __init__(self):
        self.requested = False
        self._previous = None

    def __enter__(self):
        try:
            self._previous = signal.signal(signal.SIGINT, self._handle)
        except ValueError:  # not the main thread: no handler, KeyboardInterrupt behaves as usual
            self._previous = None
        return self

    def _handle(self, signum, frame):
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True
        print("\ninterrupt: finishing this chunk, then saving a checkpoint (Ctrl-C again to abort)",
              file=sys.stderr, flush=True)

    def __exit__(self, *exc):
        if self._previous is not None:
            signal.signal(signal.SIGINT, self._previous)
        return False


# ---------------------------------------------------------------------------------------------------------
def _json_value(v):
    v = v.item() if hasattr(v, "item") else v
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def read_metrics(run_dir: Path) -> list[dict]:
    path = Path(run_dir) / METRICS_FILE
    if not path.exists():
        return []
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]


def _truncate_metrics(run_dir: Path, last_update: int) -> None:
    """Drop metric lines written after the checkpoint we resume from (they will be recomputed)."""
    rows = [r for r in read_metrics(run_dir) if r["update"] <= last_update]
    text = "".join(json.dumps(r) + "\n" for r in rows)
    ckpt.atomic_write_bytes(Path(run_dir) / METRICS_FILE, text.encode())


def make_policy_evaluator(trainer: ppo.Trainer, num_episodes: int | None = None):
    """Compiled ``evaluate(params, obs_norm[, env_params]) -> {"eval_success_rate", ...}``: complete
    episodes of the deterministic policy (the Gaussian's mean) in the training scenario(s). The worlds are
    the same at every evaluation of a run (a fixed key), so the curve compares policies, not worlds."""
    from quadjax.evaluation import make_episode_runner, summarize

    config = trainer.config
    episodes = config.eval_episodes if num_episodes is None else num_episodes
    policy_apply = ppo.make_policy_apply(config)
    key = jax.random.fold_in(ppo.seed_key(config.seed), 10_000)

    @jax.jit
    def outcomes(params, obs_norm, env_params):
        def policy(obs, k):
            return policy_apply(params, obs_norm, obs, deterministic=True)

        return make_episode_runner(trainer.env, policy, episodes)(key, env_params)

    def evaluate(params, obs_norm, env_params=None) -> dict:
        env_params = trainer.env_params if env_params is None else env_params
        row = summarize(jax.device_get(outcomes(params, obs_norm, env_params)), "train")
        keys = ("success_rate", "collision_rate", "timeout_rate", "progression", "ape_m", "mean_return")
        return {f"eval_{k}": float(row[k]) for k in keys}

    return evaluate


def train(config: TrainConfig, run_dir: Path, resume: bool = False, log=print) -> int:
    """Run (or resume) a training run in ``run_dir``; returns the process exit status."""
    run_dir = Path(run_dir)
    checkpoint_path = run_dir / ckpt.CHECKPOINT_FILE
    if not resume and (checkpoint_path.exists() or (run_dir / METRICS_FILE).exists()):
        raise ConfigError(f"{run_dir} already holds a run; use --resume {run_dir} or another --out")
    try:  # builds the environment, which validates scenario and env_overrides, before any compilation
        trainer = ppo.make_trainer(config)
    except ValueError as err:
        raise ConfigError(f"environment (scenario / env_overrides): {err}") from None
    run_dir.mkdir(parents=True, exist_ok=True)
    save_yaml(config, run_dir / "config.yaml")
    key = ppo.seed_key(config.seed)
    substeps = getattr(trainer.env, "num_sim_substeps", 1)

    log(f"run directory: {run_dir}")
    log(
        f"{config.num_envs} envs x {config.num_steps} steps = {config.batch_size} agent steps per update, "
        f"{trainer.num_updates} updates ({trainer.num_updates * config.batch_size:,} agent steps, "
        f"{trainer.num_updates * config.batch_size * substeps:,} simulation steps); "
        f"scenario {config.scenario!r}; device {jax.devices()[0].platform}"
    )
    t0 = time.perf_counter()
    if resume and checkpoint_path.exists():
        template = jax.eval_shape(trainer.init, key)
        saved_config, runner, meta = ckpt.restore_runner(checkpoint_path, template)
        if config.lr_schedule == "linear" and saved_config.total_steps != config.total_steps:
            log("warning: total_steps changed on resume; the linear learning-rate schedule changes with it")
        wall = float(meta.get("time_s", 0.0))
        _truncate_metrics(run_dir, int(runner.update))
        log(f"resuming from update {int(runner.update)}")
    else:
        if resume:
            log("no checkpoint yet: starting the run from the beginning")
            _truncate_metrics(run_dir, 0)
        runner = jax.jit(trainer.init)(key, trainer.env_params)
        wall = 0.0
    done = int(runner.update)
    chunk = config.updates_per_chunk
    compiled: dict[int, object] = {}

    def step_fn(n: int):
        if n not in compiled:
            c0 = time.perf_counter()
            compiled[n] = trainer.compile_updates(runner, n)
            log(f"compiled {n} update(s) per call in {time.perf_counter() - c0:.1f} s")
        return compiled[n]

    progress = Progress(trainer.num_updates, config.batch_size)
    last_saved = done
    status = 0
    evaluator = None

    def save() -> None:
        nonlocal last_saved
        ckpt.save_checkpoint(checkpoint_path, config, runner, time_s=wall)
        last_saved = int(runner.update)

    with StopFlag() as stop, (run_dir / METRICS_FILE).open("a") as metrics_file:
        if done < trainer.num_updates:
            step_fn(min(chunk, trainer.num_updates - done))
        log(f"setup took {time.perf_counter() - t0:.1f} s")
        while done < trainer.num_updates and not stop.requested:
            n = min(chunk, trainer.num_updates - done)
            fn = step_fn(n)
            c0 = time.perf_counter()
            runner, metrics = fn(runner)
            metrics = jax.device_get(metrics)
            dt = time.perf_counter() - c0
            wall += dt
            rate = n * config.batch_size / dt
            evaluation = {}
            if config.eval_every and (done + n) // config.eval_every > done // config.eval_every:
                e0 = time.perf_counter()
                evaluator = evaluator or make_policy_evaluator(trainer)
                evaluation = evaluator(runner.train_state.params, runner.obs_norm)
                evaluation["eval_s"] = time.perf_counter() - e0
            for i in range(n):
                row = {k: _json_value(v[i]) for k, v in metrics.items()}
                row["agent_steps"] = row["update"] * config.batch_size
                row["sim_steps"] = row["agent_steps"] * substeps
                row.update(time_s=wall - dt * (n - 1 - i) / n, agent_steps_per_s=rate, sim_steps_per_s=rate * substeps)
                if i == n - 1:
                    row.update(evaluation)
                metrics_file.write(json.dumps(row) + "\n")
            metrics_file.flush()
            done += n
            progress.update(done, rate, row, final=done >= trainer.num_updates)
            if config.checkpoint_every and done - last_saved >= config.checkpoint_every:
                save()
        if done < trainer.num_updates:  # stopped by Ctrl-C
            save()
            log(f"\nstopped after update {done}/{trainer.num_updates}; checkpoint saved. "
                f"Continue with: python train.py --resume {run_dir}")
            status = 130
    if status == 0:
        if last_saved != done or not checkpoint_path.exists():
            save()
        ckpt.save_policy(run_dir / ckpt.POLICY_FILE, config, runner.train_state.params, runner.obs_norm,
                         update=done, agent_steps=done * config.batch_size)
        log(f"done: {done} updates in {_duration(wall)} of training "
            f"({done * config.batch_size / max(wall, 1e-9):,.0f} agent steps/s)")
    plot_learning_curve(read_metrics(run_dir), run_dir / CURVE_FILE, title=str(run_dir))
    log(f"wrote {run_dir / CURVE_FILE}")
    return status


# ---------------------------------------------------------------------------------------------------------
def _rolling(xs, ws, window: int):
    """Episode-count-weighted rolling mean of per-update values (None where nothing finished)."""
    out, num, den = [], [], []
    for x, w in zip(xs, ws, strict=True):
        ok = x is not None and w
        num.append(x * w if ok else 0.0)
        den.append(w if ok else 0.0)
        n, d = sum(num[-window:]), sum(den[-window:])
        out.append(n / d if d > 0 else float("nan"))
    return out


def plot_learning_curve(rows: list[dict], path: Path, title: str = "") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(14, 7.5), constrained_layout=True)
    if not rows:
        fig.savefig(path)
        plt.close(fig)
        return
    steps = [r["agent_steps"] for r in rows]
    eps = [r.get("episodes") or 0 for r in rows]
    window = max(1, len(rows) // 25)

    def series(key):
        return [r.get(key) for r in rows]

    def nanlist(xs):
        return [float("nan") if x is None else x for x in xs]

    ax = axes[0, 0]
    ax.scatter(steps, nanlist(series("episode_return")), s=6, alpha=0.35, label="per update")
    ax.plot(steps, _rolling(series("episode_return"), eps, window), lw=2, label=f"rolling ({window} updates)")
    ax.set(title="episode return", xlabel="agent steps")
    ax.legend(fontsize=8)
    ax = axes[0, 1]
    for key, colour in (("success_rate", "tab:green"), ("collision_rate", "tab:red"), ("timeout_rate", "tab:gray")):
        ax.plot(steps, _rolling(series(key), eps, window), color=colour, lw=2, label=key.replace("_rate", ""))
    evals = [r for r in rows if r.get("eval_success_rate") is not None]
    if evals:
        for key, colour in (("eval_success_rate", "tab:green"), ("eval_collision_rate", "tab:red")):
            ax.plot([r["agent_steps"] for r in evals], [r[key] for r in evals], "o--", color=colour, ms=4,
                    label=key.replace("_rate", "").replace("_", " ") + " (deterministic)")
    ax.set(title="episode outcomes (training rollouts; o: evaluation)", xlabel="agent steps", ylim=(-0.02, 1.02))
    ax.legend(fontsize=8)
    ax = axes[0, 2]
    ax.plot(steps, nanlist(series("reward_mean")), lw=1)
    ax.set(title="mean reward per agent step (rollouts)", xlabel="agent steps")
    ax = axes[1, 0]
    ax.plot(steps, _rolling(series("ape_m"), eps, window), lw=2, label="APE [m]")
    ax.plot(steps, [10 * p for p in _rolling(series("progression"), eps, window)], lw=2, label="10 x progression")
    ax.set(title="path error and progression", xlabel="agent steps")
    ax.legend(fontsize=8)
    ax = axes[1, 1]
    ax.semilogy(steps, nanlist(series("loss_value")), lw=1, label="value loss")
    ax.set(title="value loss", xlabel="agent steps")
    ax = axes[1, 2]
    ax.plot(steps, nanlist(series("loss_entropy")), lw=1, label="entropy")
    ax.plot(steps, nanlist(series("action_std")), lw=1, label="action std")
    ax.plot(steps, [100 * (x or 0) for x in series("loss_approx_kl")], lw=1, label="100 x approx KL")
    ax.set(title="policy", xlabel="agent steps")
    ax.legend(fontsize=8)
    fig.suptitle(f"PPO training {title}")
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    args = parse_train_args(argv)
    enable_compilation_cache()
    try:
        return train(args.config, args.run_dir, args.resume)
    except (ConfigError, ckpt.CheckpointError) as err:
        print(f"train.py: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("\naborted; the last checkpoint (if any) is intact", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
