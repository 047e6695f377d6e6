"""Success per row of the runs named on the command line (files NAME_all_sSEED.json of eval.sh), on evaluation
seeds 12345 / 31337, and the mean +- sd over the runs of each run's two-evaluation-seed mean.

    python results/issue11/s15/table.py sphd1 sphd2
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
ROWS = ("beginner", "intermediate", "proficient", "expert", "dead_end", "wall_gap", "forest", "slalom", "helix",
        "vertical", "horizontal")
SEEDS = (12345, 31337)


def load(name: str) -> dict[str, list[tuple[float, float]]]:
    """{row: [(success %, APE m) per evaluation seed]}."""
    out: dict[str, list[tuple[float, float]]] = {}
    for seed in SEEDS:
        path = HERE / f"{name}_all_s{seed}.json"
        if path.exists():
            for row in json.loads(path.read_text())["rows"]:
                out.setdefault(row["scenario"], []).append((100.0 * row["success_rate"], row["ape_m"]))
    return out


def main(names: list[str]) -> None:
    per = {n: load(n) for n in names}
    print(f"| row (S = {' / '.join(map(str, SEEDS))}) | " + " | ".join(names) + " | mean ± sd over runs |")
    print("|---|" + "---|" * (len(names) + 1))
    for row in ROWS:
        cells = [" / ".join(f"{s:.0f}" for s, _ in per[n].get(row, [])) or "–" for n in names]
        means = [np.mean([s for s, _ in per[n][row]]) for n in names if row in per[n]]
        sd = f" ± {np.std(means, ddof=1):.1f}" if len(means) > 1 else ""
        print(f"| {row} | {' | '.join(cells)} | {np.mean(means):.1f}{sd} |")
    ape = [round(float(np.mean([a for _, a in per[n]["beginner"]])), 2) for n in names if "beginner" in per[n]]
    print("beginner APE per run [m]:", ape)


if __name__ == "__main__":
    main(sys.argv[1:])
