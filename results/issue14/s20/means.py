"""Session 20's learning check against session 15 (issue 14): success per scenario of each training seed on both
evaluation seeds, session 15 -> session 20, and the means over every (training seed, evaluation seed) pair.

    python results/issue14/s20/means.py
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

R = Path(__file__).resolve().parents[2]
EVAL_SEEDS = (12345, 31337)


def success(path: Path) -> dict[str, float]:
    data = json.loads(path.read_text())
    data = data["rows"] if isinstance(data, dict) and "rows" in data else data
    return {r["scenario"]: r["success_rate"] for r in data}


def old(seed: int, e: int) -> dict[str, float]:
    return success(R / f"issue11/s15/sphdh{seed}_all_s{e}.json")


def new(seed: int, e: int) -> dict[str, float]:
    return success(R / f"issue14/s20/s20_s{seed}_all_s{e}.json")


seeds = [s for s in (1, 2, 3) if all((R / f"issue14/s20/s20_s{s}_all_s{e}.json").exists() for e in EVAL_SEEDS)]
print("| scenario | " + " | ".join(f"seed {s}" for s in seeds) + f" | mean of {2 * len(seeds)} |")
print("|---|" + "---|" * (len(seeds) + 1))
for name in old(1, EVAL_SEEDS[0]):
    cells, before, after = [], [], []
    for s in seeds:
        o = [old(s, e)[name] for e in EVAL_SEEDS]
        n = [new(s, e)[name] for e in EVAL_SEEDS]
        cells.append(f"{o[0]:.2f} / {o[1]:.2f} -> {n[0]:.2f} / {n[1]:.2f}")
        before += o
        after += n
    print(f"| {name} | " + " | ".join(cells) + f" | {np.mean(before):.3f} -> {np.mean(after):.3f} |")
