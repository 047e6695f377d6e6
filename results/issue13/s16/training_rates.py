"""Training-episode outcomes of runs over a window of updates (issue 13, session 16): mean success / time-out /
collision rate of the training episodes that ended in updates [a, b), and the deterministic in-training
evaluations (16 episodes of the training mixture, with the run's perturbations) in that window.

    python results/issue13/s16/training_rates.py A B RUN_DIR...
"""
import json
import sys

import numpy as np

a, b = int(sys.argv[1]), int(sys.argv[2])
for run in sys.argv[3:]:
    rows = [json.loads(line) for line in open(f"{run}/metrics.jsonl")]
    window = [r for r in rows if a < r["update"] <= b]

    def mean(k, window=window):
        v = [r[k] for r in window if r.get(k) is not None and r[k] == r[k]]
        return 100 * float(np.mean(v)) if v else float("nan")

    ev = [(r["update"], round(100 * r["eval_success_rate"])) for r in window if "eval_success_rate" in r]
    print(f"{run}: updates {a + 1}-{min(b, rows[-1]['update'])}: success {mean('success_rate'):.1f} %, "
          f"time-out {mean('timeout_rate'):.1f} %, collision {mean('collision_rate'):.1f} %; evaluations {ev}")
