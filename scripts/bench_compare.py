"""Before / after throughput in one run on one machine: ``python -m quadjax.bench all --json`` of an
earlier commit and of the working tree, alternately, and train.py's time to its first update on a warm cache.

    python scripts/bench_compare.py --base REV [--rounds 2] [--json compare.json] [--no-startup]
        [--startup-rounds 1]

The base revision is checked out into a temporary git worktree (removed afterwards) and run with this
checkout's virtual environment, so both sides use the same packages. Rounds alternate base / head, so that a
machine whose load drifts treats both alike; each figure is the median over rounds (each round's own figures
are medians of repeats after a warm-up, `quadjax.bench.measure`). The start-up time is the wall time from
launching ``python train.py`` (default config, a fresh run directory) to its "setup took" line: once per side to
fill its cache, then ``--startup-rounds`` times per side alternately on the warm cache (median reported); each
run is stopped there (SIGINT). ``--rounds 0`` times only the start-up.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from quadjax.bench import cpu_description, load_average

REPO = Path(__file__).resolve().parents[1]
KEYS = ("sim_steps_per_s", "agent_steps_per_s", "train_agent_steps_per_s")


def bench_all(tree: Path) -> dict:
    out = subprocess.run([sys.executable, "-m", "quadjax.bench", "all", "--json"], cwd=tree, capture_output=True,
                         text=True, env={**os.environ, "PYTHONPATH": str(tree)})
    if out.returncode != 0:
        raise RuntimeError(f"bench all in {tree} failed:\n{out.stderr[-3000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def startup_s(tree: Path, cache: Path) -> float:
    """Seconds from launching train.py to its "setup took" line (then SIGINT and wait for it to exit)."""
    with tempfile.TemporaryDirectory() as run:
        t0 = time.perf_counter()
        proc = subprocess.Popen([sys.executable, "train.py", "--out", f"{run}/r"], cwd=tree, text=True,
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                env={**os.environ, "PYTHONPATH": str(tree), "QUADJAX_JAX_CACHE": str(cache)})
        elapsed = None
        for line in proc.stdout:
            if "setup took" in line:
                elapsed = time.perf_counter() - t0
                proc.send_signal(signal.SIGINT)
                break
        proc.communicate(timeout=600)
        if elapsed is None:
            raise RuntimeError(f"train.py in {tree} ended before its first update")
        return elapsed


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--base", required=True, help="the earlier revision (e.g. a commit hash)")
    p.add_argument("--rounds", type=int, default=2)
    p.add_argument("--json", default=None)
    p.add_argument("--no-startup", action="store_true", help="skip train.py's time to its first update")
    p.add_argument("--startup-rounds", type=int, default=1,
                   help="warm start-ups timed per side, alternately (after one that fills each side's cache)")
    a = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp) / "base"
        subprocess.run(["git", "worktree", "add", "--detach", str(base), a.base], cwd=REPO, check=True,
                       capture_output=True)
        try:
            sides = {"base": base, "head": REPO}
            runs: dict[str, list[dict]] = {"base": [], "head": []}
            for r in range(a.rounds):
                for name, tree in sides.items():
                    load = load_average()  # here, not from the result: the base's benchmark may predate it
                    runs[name].append({**bench_all(tree), "load_before": load})
                    print(f"round {r + 1} {name}: " + ", ".join(f"{k} {runs[name][-1][k]:,.0f}" for k in KEYS)
                          + f" (load average before {load})", flush=True)
            startup, startups = {}, {"base": [], "head": []}
            if not a.no_startup:
                for name, tree in sides.items():
                    startup_s(tree, Path(tmp) / f"cache_{name}")  # fills the cache
                for _ in range(a.startup_rounds):
                    for name, tree in sides.items():
                        startups[name].append(startup_s(tree, Path(tmp) / f"cache_{name}"))
                        print(f"{name}: train.py at its first update after {startups[name][-1]:.1f} s (warm cache)",
                              flush=True)
                startup = {name: statistics.median(v) for name, v in startups.items()}
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(base)], cwd=REPO, capture_output=True)
    result = {"base": a.base, "head": subprocess.run(["git", "rev-parse", "HEAD"], cwd=REPO, capture_output=True,
                                                    text=True).stdout.strip(),
              "rounds": a.rounds, "device": runs["head"][-1]["device"] if runs["head"] else "1 x cpu",
              "cpu": cpu_description(), "runs": runs}
    for k in KEYS if a.rounds else ():
        b, h = (statistics.median(x[k] for x in runs[name]) for name in ("base", "head"))
        result[k] = {"base": b, "head": h, "ratio": h / b}
    if startup:
        result["startup_s"] = {**startup, "ratio": startup["head"] / startup["base"], "runs": startups}
    print(json.dumps({k: v for k, v in result.items() if k != "runs"}, indent=1))
    if a.json:
        Path(a.json).parent.mkdir(parents=True, exist_ok=True)
        Path(a.json).write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()
