"""The learning check of the XLA option (issue 14, session 17): the default config's three training seeds
trained with quadjax's XLA:CPU option (runs/flag_sN) against session 15's three (same config, same seeds,
JAX's defaults: results/issue11/s15/sphdh_sN_run).

    python results/issue14/s17/curves.py [RUN_DIR_PATTERN]   (default runs/flag_s{seed})

Session 17's stopped runs (update 506): RUN_DIR_PATTERN = "results/issue14/s17/flag_s{seed}_run".

Prints (1) the first updates' losses side by side (same seed: equal to float32 rounding at first, then apart
as any rounding difference grows in a chaotic training loop), (2) training success and collision rates over
windows of updates, per seed and as the mean over the three seeds."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

OLD = "results/issue11/s15/sphdh_s{seed}_run/metrics.jsonl"
NEW = (sys.argv[1] if len(sys.argv) > 1 else "runs/flag_s{seed}") + "/metrics.jsonl"


def rows(pattern: str, seed: int) -> list[dict]:
    path = Path(pattern.format(seed=seed))
    return [json.loads(line) for line in path.read_text().splitlines()] if path.exists() else []


def window(rs: list[dict], key: str, lo: int, hi: int) -> float:
    v = [r[key] for r in rs if lo <= r["update"] <= hi and r.get(key) is not None]
    return float(np.mean(v)) if v else float("nan")


old = {s: rows(OLD, s) for s in (1, 2, 3)}
new = {s: rows(NEW, s) for s in (1, 2, 3)}
print("first updates, seed 1 (JAX defaults | quadjax's XLA option):")
for u in (1, 2, 3, 5, 10, 20):
    o = next((r for r in old[1] if r["update"] == u), None)
    n = next((r for r in new[1] if r["update"] == u), None)
    if o and n:
        print(f"  update {u:3d}: loss_total {o['loss_total']:.6g} | {n['loss_total']:.6g}   "
              f"loss_bc {o['loss_bc']:.6g} | {n['loss_bc']:.6g}   grad_norm {o['grad_norm']:.6g} | {n['grad_norm']:.6g}"
              )
done = min((max(r["update"] for r in rs) for rs in new.values() if rs), default=0)  # seeds trained so far
edges = [w for w in (1, 100, 200, 300, 400, 500, 600, 700, 793) if w <= done] + ([done] if done % 100 else [])
print(f"\ntraining success / collision rate per window of updates (updates done by all new seeds: {done})")
print("| updates | " + " | ".join(f"seed {s} old / new" for s in (1, 2, 3)) + " | mean old / new |")
print("|---|---|---|---|---|")
for lo, hi in zip(edges[:-1], edges[1:], strict=True):
    cells, mo, mn = [], [], []
    for s in (1, 2, 3):
        so, sn = window(old[s], "success_rate", lo, hi), window(new[s], "success_rate", lo, hi)
        co, cn = window(old[s], "collision_rate", lo, hi), window(new[s], "collision_rate", lo, hi)
        cells.append(f"{so:.2f} / {sn:.2f} (coll {co:.2f} / {cn:.2f})")
        mo.append(so)
        mn.append(sn)
    print(f"| {lo}-{hi} | " + " | ".join(cells) + f" | {np.mean(mo):.2f} / {np.mean(mn):.2f} |")

print("\nin-training evaluation (16 episodes of the training mixture, eval_success_rate) every 100 updates, old / new")
print("| update | " + " | ".join(f"seed {s}" for s in (1, 2, 3)) + " | mean old / new |")
print("|---|---|---|---|---|")
for u in range(100, done + 1, 100):
    cells, mo, mn = [], [], []
    for s in (1, 2, 3):
        o, n = (next((r["eval_success_rate"] for r in rs[s]
                      if r["update"] == u and r.get("eval_success_rate") is not None), None) for rs in (old, new))
        cells.append(f"{o:.2f} / {n:.2f}" if o is not None and n is not None else "-")
        if o is not None and n is not None:
            mo.append(o)
            mn.append(n)
    print(f"| {u} | " + " | ".join(cells) + f" | {np.mean(mo):.2f} / {np.mean(mn):.2f} |")
