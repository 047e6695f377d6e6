"""Issue 11's ablation table from evaluation JSON files (`evaluate.py --json`), as markdown.

Each row is a recipe; its cells are the mean +- std over *training* seeds of the 100-episode success rate,
each training seed's value being the mean over the evaluation seeds it was scored on. Usage:

    python scripts/ablation_table.py results/issue11/ablation.yaml

where the YAML maps a row label to ``{config: ..., steps: ..., seeds: {training_seed: [json, json, ...]}}``.
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

import yaml

RANDOM = ("intermediate", "proficient", "expert")
NOVEL = ("wall_gap", "forest", "slalom")
COLUMNS = (*RANDOM, "dead_end", *NOVEL)


def _rates(files: list[str]) -> tuple[dict[str, float], int]:
    """Success per scenario averaged over the given evaluation files, and how many evaluation seeds they hold."""
    per: dict[str, list[float]] = {}
    seeds = set()
    for f in files:
        result = json.loads(Path(f).read_text())
        seeds.add(result["seed"])
        for row in result["rows"]:
            per.setdefault(row["scenario"], []).append(100.0 * row["success_rate"])
    return {k: statistics.fmean(v) for k, v in per.items()}, len(seeds)


def _cell(values: list[float]) -> str:
    if not values:
        return "–"
    if len(values) == 1:
        return f"{values[0]:.1f}"
    return f"{statistics.fmean(values):.1f} ± {statistics.stdev(values):.1f}"


def table(spec: dict) -> str:
    head = ["recipe", "config", "agent steps", "training seeds", *COLUMNS, "mean random", "mean novel"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for label, row in spec.items():
        scored = [_rates(files) for files in row["seeds"].values()]
        seeds = [rates for rates, _ in scored]
        evals = {n for _, n in scored}
        cells = [_cell([s[c] for s in seeds if c in s]) for c in COLUMNS]
        rand = [statistics.fmean(s[c] for c in RANDOM) for s in seeds if all(c in s for c in RANDOM)]
        nov = [statistics.fmean(s[c] for c in NOVEL) for s in seeds if all(c in s for c in NOVEL)]
        names = ", ".join(str(k) for k in row["seeds"])
        seed_txt = f"{len(seeds)} ({names}; {'/'.join(map(str, sorted(evals)))} eval seed(s))"
        lines.append("| " + " | ".join(
            [label, f"`{row['config']}`", str(row["steps"]), seed_txt, *cells, _cell(rand), _cell(nov)]
        ) + " |")
    return "\n".join(lines)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("spec", help="YAML: row label -> {config, steps, seeds: {training seed: [eval JSON files]}}")
    args = p.parse_args()
    print(table(yaml.safe_load(Path(args.spec).read_text())))


if __name__ == "__main__":
    main()
