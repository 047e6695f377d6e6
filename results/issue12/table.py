"""The spherical PPO students (configs/spherical_ppo.yaml, training seeds 1-3) on evaluation seeds 12345 / 31337:
success per row and seed, mean +- sd over training seeds of each seed's two-evaluation-seed mean.

    python results/issue12/table.py
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
ROWS = ("beginner", "intermediate", "proficient", "expert", "dead_end", "wall_gap", "forest", "slalom", "helix",
        "vertical", "horizontal")
RANDOM, NOVEL = ("intermediate", "proficient", "expert"), ("wall_gap", "forest", "slalom")
FILES = {
    1: ["sph1_sub_s12345.json", "sph1_sub_s31337.json", "sph1_unseen_s12345.json", "sph1_unseen_s31337.json"],
    2: ["sph2_all_s12345.json", "sph2_all_s31337.json"],
    3: ["sph3_all_s12345.json", "sph3_all_s31337.json"],
}


def load(names: list[str]) -> dict[str, list[tuple[float, float]]]:
    """{row: [(success %, APE m) per evaluation seed]} from evaluate.py's JSON files."""
    out: dict[str, list[tuple[float, float]]] = {}
    for name in names:
        for row in json.loads((HERE / name).read_text())["rows"]:
            out.setdefault(row["scenario"], []).append((100.0 * row["success_rate"], row["ape_m"]))
    return out


def main() -> None:
    per = {seed: load(names) for seed, names in FILES.items()}
    print("| row (S = 12345 / 31337) | seed 1 | seed 2 | seed 3 | mean ± sd over seeds |")
    print("|---|---|---|---|---|")
    for row in ROWS:
        cells = [" / ".join(f"{s:.0f}" for s, _ in per[seed][row]) for seed in FILES]
        means = [np.mean([s for s, _ in per[seed][row]]) for seed in FILES]
        print(f"| {row} | {' | '.join(cells)} | {np.mean(means):.1f} ± {np.std(means, ddof=1):.1f} |")
    ape = [np.mean([a for _, a in per[seed]["beginner"]]) for seed in FILES]
    print("beginner APE per seed [m]:", np.round(ape, 2).tolist())
    for label, rows in (("random", RANDOM), ("novel", NOVEL)):
        means = [np.mean([np.mean([s for s, _ in per[seed][r]]) for r in rows]) for seed in FILES]
        print(f"{label}: {np.round(means, 1).tolist()} -> {np.mean(means):.1f} ± {np.std(means, ddof=1):.1f}")


if __name__ == "__main__":
    main()
