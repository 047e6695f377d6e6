"""Success (collision) per row for groups of runs, on evaluation seeds 12345 / 31337, with each group's mean over
its runs of the two-seed means (issue 13, session 16).

    python results/issue13/s16/table.py robust nominal=sphdh1,sphdh2,sphdh3 crossing=rcsph1,rcsph2,rcsph3
    python results/issue13/s16/table.py nominal nominal=sphdh1,sphdh2,sphdh3 crossing=rcsph1,rcsph2,rcsph3

``robust`` reads NAME_robust_sSEED.json (this folder; the shipped policy's is ``shipped``), ``nominal`` reads
NAME_nominal_sSEED.json here or, for the nominal students, NAME_all_sSEED.json of results/issue11/s15.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from quadjax.robustness import rows as suite_rows

HERE = Path(__file__).parent
S15 = HERE.parents[1] / "issue11" / "s15"
SEEDS = (12345, 31337)
NOMINAL_ROWS = ("beginner", "intermediate", "proficient", "expert", "dead_end", "vertical", "wall_gap", "forest",
                "slalom")


def load(kind: str, name: str) -> dict[str, list[dict]]:
    """{row: [result row per evaluation seed]}."""
    out: dict[str, list[dict]] = {}
    for seed in SEEDS:
        candidates = [HERE / f"{name}_{kind}_s{seed}.json"]
        if kind == "nominal":
            candidates.append(S15 / f"{name}_all_s{seed}.json")
        if kind == "robust" and name.startswith("sphdh1"):
            candidates.append(HERE / f"shipped_robust_s{seed}.json")  # seed 1 is the shipped policy
        path = next((p for p in candidates if p.exists()), None)
        if path is not None:
            for row in json.loads(path.read_text())["rows"]:
                out.setdefault(row["scenario"], []).append(row)
    return out


def main(kind: str, groups: list[str]) -> None:
    parsed = [(g.split("=")[0], g.split("=")[1].split(",")) for g in groups]
    data = {n: load(kind, n) for _, names in parsed for n in names}
    present = {r for d in data.values() for r in d}
    rows = NOMINAL_ROWS if kind == "nominal" else [r[0] for r in suite_rows() if r[0] in present]
    header = [f"{g}: {n}" for g, names in parsed for n in names] + [f"{g} mean" for g, _ in parsed]
    print(f"| row (S = {' / '.join(map(str, SEEDS))}) | " + " | ".join(header) + " |")
    print("|---|" + "---|" * len(header))
    for row in rows:
        cells, means = [], []
        for _, names in parsed:
            group = []
            for n in names:
                rs = data[n].get(row, [])
                cells.append(" / ".join(f"{100 * r['success_rate']:.0f}" for r in rs) or "–")
                if rs:
                    group.append(np.mean([100 * r["success_rate"] for r in rs]))
            means.append(f"{np.mean(group):.1f}" if group else "–")
        print(f"| {row} | " + " | ".join(cells + means) + " |")
    if kind == "nominal":
        for g, names in parsed:
            ape = [round(float(np.mean([r["ape_m"] for r in data[n]["beginner"]])), 2) for n in names
                   if "beginner" in data[n]]
            print(f"{g}: beginner APE per run [m]: {ape}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2:])
