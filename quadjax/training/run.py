"""The training run as a library function: run directory, metrics, checkpoints, resume, evaluation, curves.

    from quadjax.training.config import TrainConfig
    from quadjax.training.run import Callbacks, train
    status = train(TrainConfig(total_steps=2e6), "runs/x", callbacks=Callbacks(on_metrics=my_logger))

``train.py`` is only its command line. RUN_DIR receives ``config.yaml`` (resolved), ``metrics.jsonl`` (one
line per PPO update), atomic ``checkpoint.msgpack`` every ``checkpoint_every`` updates, and at the end
``policy.msgpack`` and ``learning_curve.png``. A signal (Ctrl-C, SIGTERM) finishes the running chunk, saves a
checkpoint and returns 130; a second Ctrl-C aborts at once (the last checkpoint stays valid). A resumed run is
bit-identical to an uninterrupted one. The compiled program itself is `quadjax.training.ppo.make_trainer` on the
config's task (its env and teacher, `quadjax.training.task.make_task_trainer`), scaled over seeds and devices by
`quadjax.training.scaling`.
"""

from __future__ import annotations

import json
import math
import os
import signal
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import jax
import numpy as np

from quadjax.runtime import devices as qdev
from quadjax.training import checkpoint as ckpt
from quadjax.training import ppo, task
from quadjax.training.config import ConfigError, TrainConfig, save_yaml
from quadjax.training.run_dir import seed_dir, seeds_in

METRICS_FILE = "metrics.jsonl"
CURVE_FILE = "learning_curve.png"
#: Metric keys that depend on wall-clock time (excluded when comparing runs for determinism).
TIMING_KEYS = ("time_s", "agent_steps_per_s", "sim_steps_per_s", "eval_s")


@dataclass
class Callbacks:
    """Hooks of a training run (all optional; called on process 0 and every other process alike).

    * ``log(line)``: each status line (run layout, compile times, resume, the final summary);
    * ``on_progress(done, agent_steps_per_s, last_metrics, final)``: after every compiled chunk of updates
      (default: `Progress`, a progress bar on stderr);
    * ``on_metrics(seed, row)``: every row written to ``metrics.jsonl`` (one per update and seed);
    * ``on_evaluation(update, seed, results)``: each deterministic evaluation (``eval_every``);
    * ``on_checkpoint(update, paths)``: after each checkpoint was written atomically.
    """

    log: Callable[[str], None] = print
    on_progress: Callable[[int, float, dict, bool], None] | None = None
    on_metrics: Callable[[int, dict], None] | None = None
    on_evaluation: Callable[[int, int, dict], None] | None = None
    on_checkpoint: Callable[[int, list[Path]], None] | None = None


# ---------------------------------------------------------------------------------------------------------
class Progress:
    """One-line progress bar on stderr (plain text lines when stderr is not a terminal); the default
    ``Callbacks.on_progress``."""

    def __init__(self, total_updates: int, batch_size: int, stream=sys.stderr):
        self.total, self.batch_size, self.stream = total_updates, batch_size, stream
        self.tty = stream.isatty()
        self.last_print = 0.0
        self.last_eval = None
        self.rate = None

    def __call__(self, done: int, steps_per_s: float, metrics: dict, final: bool = False) -> None:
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
    """SIGINT/SIGTERM handler: the first signal asks for a clean stop (finish the chunk, save a checkpoint),
    a second Ctrl-C raises KeyboardInterrupt. SIGTERM is what SLURM and most schedulers send before they
    kill a job, so a preempted run keeps its progress.

    In a ``jax.distributed`` run the signal may reach one process only (a Ctrl-C in one terminal, ``kill``
    of one task); `agreed` makes every process stop after the same chunk, since the next update and the
    checkpoint are collectives that all processes must enter.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self):
        self.requested = False
        self._previous: dict = {}

    def __enter__(self):
        for sig in self.SIGNALS:
            try:
                self._previous[sig] = signal.signal(sig, self._handle)
            except ValueError:  # not the main thread: no handler, KeyboardInterrupt behaves as usual
                pass
        return self

    def _handle(self, signum, frame):
        if self.requested and signum == signal.SIGINT:
            raise KeyboardInterrupt
        self.requested = True
        print(f"\n{signal.Signals(signum).name}: finishing this chunk, then saving a checkpoint"
              + (" (Ctrl-C again to abort)" if signum == signal.SIGINT else ""), file=sys.stderr, flush=True)

    def agreed(self) -> bool:
        """Whether any process asked to stop (a tiny all-gather when there are several processes)."""
        return bool(qdev.process_flags(self.requested).any())

    def __exit__(self, *exc):
        for sig, previous in self._previous.items():
            if previous is not None:
                signal.signal(sig, previous)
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


def next_chunk_of(done: int, chunk: int, num_updates: int, teaching_updates: int | None) -> tuple[int, bool]:
    """The next compiled call after ``done`` updates: how many updates (at most ``chunk``) and whether they need
    the teacher. A call never straddles ``teaching_updates`` (`quadjax.training.ppo.update_phases`): after it
    the untaught program runs, the same numbers for less work."""
    return ppo.update_phases(done, min(chunk, num_updates - done), teaching_updates)[0]


def train(config: TrainConfig, run_dir: Path, resume: bool = False, *, num_seeds: int | None = None,
          devices: int | None = None, callbacks: Callbacks | None = None) -> int:
    """Run (or resume) a training run in ``run_dir``; returns the exit status (0 done, 130 stopped by a signal).

    ``num_seeds`` K > 1 trains seeds ``config.seed + i`` vmapped in one program; seed s writes its metrics,
    checkpoint and policy under ``run_dir/seed_<s>/`` and the learning curve shows mean +- std over seeds
    (a resumed run finds K from those directories). ``devices``: the environment batch is sharded over that
    many devices (default all; with ``jax.distributed``, all devices of all processes). Only process 0
    writes files.
    """
    from quadjax.evaluation.plotting import plot_learning_curve, plot_seed_curves
    from quadjax.training import scaling
    from quadjax.training.evaluator import make_policy_evaluator

    cb = Callbacks() if callbacks is None else callbacks
    log = cb.log
    run_dir = Path(run_dir)
    if resume and num_seeds is None:
        num_seeds = max(1, len(seeds_in(run_dir)))
    num_seeds = 1 if num_seeds is None else num_seeds
    if num_seeds < 1:
        raise ConfigError(f"--num-seeds {num_seeds}: must be >= 1")
    multi = num_seeds > 1
    seeds = [config.seed + i for i in range(num_seeds)]
    if config.seed + num_seeds > 10_000:
        raise ConfigError(f"seed {config.seed} + --num-seeds {num_seeds} must stay below 10000")
    dirs = [seed_dir(run_dir, s) for s in seeds] if multi else [run_dir]
    configs = [config.replace(seed=s) for s in seeds] if multi else [config]
    if not resume and any((d / ckpt.CHECKPOINT_FILE).exists() or (d / METRICS_FILE).exists() for d in dirs):
        raise ConfigError(f"{run_dir} already holds a run; use --resume {run_dir} or another --out")
    if resume and multi != bool(seeds_in(run_dir)) and (run_dir / METRICS_FILE).exists() == multi:
        raise ConfigError(f"--resume {run_dir}: --num-seeds {num_seeds} does not match the run")
    try:  # builds the environment, which validates scenario and env_overrides, before any compilation
        trainer = task.make_task_trainer(config)
    except ConfigError:  # names its field (init_policy, ...) itself
        raise
    except ValueError as err:
        raise ConfigError(f"environment (scenario / env_overrides): {err}") from None
    mesh = scaling.make_mesh(devices)
    scaled = scaling.ScaledTrainer(trainer, num_seeds, mesh)  # checks num_envs % devices before compiling
    writer = jax.process_index() == 0
    if writer:
        for d, c in zip(dirs, configs, strict=True):
            d.mkdir(parents=True, exist_ok=True)
            save_yaml(c, d / "config.yaml")
        if multi:
            save_yaml(config, run_dir / "config.yaml")
    substeps = getattr(trainer.env, "num_sim_substeps", 1)
    total_batch = config.batch_size * num_seeds

    log(f"run directory: {run_dir}")
    log(
        f"{config.num_envs} envs x {config.num_steps} steps = {config.batch_size} agent steps per update, "
        f"{trainer.num_updates} updates ({trainer.num_updates * config.batch_size:,} agent steps, "
        f"{trainer.num_updates * config.batch_size * substeps:,} simulation steps)"
        + (f" x {num_seeds} seeds {seeds[0]}..{seeds[-1]}" if multi else "")
        + f"; scenario {config.scenario!r}; {scaled.num_devices} device(s) {mesh.devices.flat[0].platform}"
        + (f" over {jax.process_count()} processes" if jax.process_count() > 1 else "")
    )
    t0 = time.perf_counter()
    checkpoints = [d / ckpt.CHECKPOINT_FILE for d in dirs]
    have_checkpoints = all(p.exists() for p in checkpoints)
    if resume:  # every process must take the same branch (SPMD)
        seen = qdev.process_flags(have_checkpoints)
        if seen.any() and not seen.all():
            missing = [i for i, x in enumerate(seen) if not x]
            raise ConfigError(f"--resume {run_dir}: process(es) {missing} do not see the checkpoints; the run "
                              "directory must be on a file system every process shares")
    if resume and have_checkpoints:
        runners, wall = [], 0.0
        for path, s in zip(checkpoints, seeds, strict=True):
            template = jax.eval_shape(trainer.init, ppo.seed_key(s))
            saved_config, r, meta = ckpt.restore_runner(path, template)
            runners.append(r)
            wall = float(meta.get("time_s", 0.0))
        if config.lr_schedule == "linear" and saved_config.total_steps != config.total_steps:
            log("warning: total_steps changed on resume; the linear learning-rate schedule changes with it")
        updates = {int(r.update) for r in runners}
        if len(updates) != 1:
            raise ckpt.CheckpointError(f"{run_dir}: the seeds' checkpoints are at different updates {updates}")
        runner = scaled.put_runner(scaled.stack(runners))
        done = updates.pop()
        if writer:
            for d in dirs:
                _truncate_metrics(d, done)
        log(f"resuming from update {done}")
    else:
        if resume:
            log("no checkpoint yet: starting the run from the beginning")
            if writer:
                for d in dirs:
                    _truncate_metrics(d, 0)
        runner = scaled.init()
        wall = 0.0
        done = 0
    chunk = config.updates_per_chunk
    compiled: dict[tuple[int, bool], object] = {}

    def next_chunk(done: int) -> tuple[int, bool]:
        return next_chunk_of(done, chunk, trainer.num_updates, trainer.teaching_updates)

    def step_fn(n: int, teach: bool):
        if (n, teach) not in compiled:
            c0 = time.perf_counter()
            compiled[n, teach] = scaled.compile_updates(runner, n, teach)
            what = "" if teach or not trainer.teaching_updates else " without the teacher (its weight is 0 now)"
            log(f"compiled {n} update(s) per call{what} in {time.perf_counter() - c0:.1f} s")
        return compiled[n, teach]

    progress = cb.on_progress if cb.on_progress is not None else Progress(trainer.num_updates, total_batch)
    last_saved = done
    status = 0
    evaluators: list = [None] * num_seeds

    def save() -> None:
        nonlocal last_saved
        host = scaling.to_host(runner)  # a collective in a multi-process run: every process calls it
        if writer:
            for i, (path, c) in enumerate(zip(checkpoints, configs, strict=True)):
                ckpt.save_checkpoint(path, c, scaled.seed_slice(host, i), time_s=wall)
        last_saved = int(np.asarray(host.update).reshape(-1)[0])
        if cb.on_checkpoint is not None:
            cb.on_checkpoint(last_saved, checkpoints)

    metric_files = [(d / METRICS_FILE).open("a") for d in dirs] if writer else []
    try:
        with StopFlag() as stop:
            if done < trainer.num_updates:
                step_fn(*next_chunk(done))
            log(f"setup took {time.perf_counter() - t0:.1f} s")
            while done < trainer.num_updates and not stop.agreed():
                n, teach = next_chunk(done)
                fn = step_fn(n, teach)
                c0 = time.perf_counter()
                runner, metrics = fn(runner)
                metrics = scaling.to_host(metrics)
                dt = time.perf_counter() - c0
                wall += dt
                rate = n * total_batch / dt
                evaluations = [{} for _ in seeds]
                if config.eval_every and (done + n) // config.eval_every > done // config.eval_every:
                    e0 = time.perf_counter()
                    policy = scaling.to_host((runner.train_state.params, runner.obs_norm))
                    for i, s in enumerate(seeds):
                        evaluators[i] = evaluators[i] or make_policy_evaluator(trainer, seed=s)
                        evaluations[i] = evaluators[i](*scaled.seed_slice(policy, i))
                        evaluations[i]["eval_s"] = time.perf_counter() - e0
                        if cb.on_evaluation is not None:
                            cb.on_evaluation(done + n, s, evaluations[i])
                for i, metrics_file in enumerate(metric_files):
                    seed_metrics = scaled.seed_slice(metrics, i)
                    for j in range(n):
                        row = {k: _json_value(v[j]) for k, v in seed_metrics.items()}
                        if multi:
                            row["seed"] = seeds[i]
                        row["agent_steps"] = row["update"] * config.batch_size
                        row["sim_steps"] = row["agent_steps"] * substeps
                        row.update(time_s=wall - dt * (n - 1 - j) / n, agent_steps_per_s=rate,
                                   sim_steps_per_s=rate * substeps)
                        if j == n - 1:
                            row.update(evaluations[i])
                        metrics_file.write(json.dumps(row) + "\n")
                        if cb.on_metrics is not None:
                            cb.on_metrics(seeds[i], row)
                    metrics_file.flush()
                done += n
                last_row = {k: _json_value(np.asarray(v).reshape(-1)[-1]) for k, v in metrics.items()}
                last_row.update(evaluations[0])
                progress(done, rate, last_row, done >= trainer.num_updates)
                if config.checkpoint_every and done - last_saved >= config.checkpoint_every:
                    save()
            if done < trainer.num_updates:  # stopped by Ctrl-C / SIGTERM (on any process)
                save()
                log(f"\nstopped after update {done}/{trainer.num_updates}; checkpoint saved. "
                    f"Continue with: python train.py --resume {run_dir}")
                status = 130
    finally:
        for f in metric_files:
            f.close()
    if status == 0:
        if last_saved != done or not all(p.exists() for p in checkpoints):
            save()
        policy = scaling.to_host((runner.train_state.params, runner.obs_norm))
        if writer:
            for i, (d, c) in enumerate(zip(dirs, configs, strict=True)):
                params, obs_norm = scaled.seed_slice(policy, i)
                ckpt.save_policy(d / ckpt.POLICY_FILE, c, params, obs_norm, update=done,
                                 agent_steps=done * config.batch_size)
        log(f"done: {done} updates in {_duration(wall)} of training "
            f"({done * total_batch / max(wall, 1e-9):,.0f} agent steps/s)")
    if writer:
        if multi:
            plot_seed_curves([read_metrics(d) for d in dirs], run_dir / CURVE_FILE, seeds, title=str(run_dir))
        else:
            plot_learning_curve(read_metrics(run_dir), run_dir / CURVE_FILE, title=str(run_dir))
        log(f"wrote {run_dir / CURVE_FILE}")
    return status
