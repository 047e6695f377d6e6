"""A policy's robustness suite as a kind x level table, success on evaluation seeds 12345 / 31337, with the
collision / time-out rates (mean over the seeds) at the last level (issue 13, session 16).

    python results/issue13/s16/level_table.py shipped
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from quadjax.robustness import LEVELS, WORLDS

HERE = Path(__file__).parent
SEEDS = (12345, 31337)


def main(name: str) -> None:
    rows: dict[str, list[dict]] = {}
    for seed in SEEDS:
        for r in json.loads((HERE / f"{name}_robust_s{seed}.json").read_text())["rows"]:
            rows.setdefault(r["scenario"], []).append(r)
    for world in WORLDS:
        print(f"| {world} | off | level 1 | level 2 | level 3 | at level 3: collision / time-out |")
        print("|---|---|---|---|---|---|")
        for kind, levels in LEVELS.items():
            names = [f"{world}/off"] + [f"{world}/{kind}={x:g}" for x in levels[1:]]
            cells = [" / ".join(f"{100 * r['success_rate']:.0f}" for r in rows.get(n, [])) + " %" for n in names]
            last = rows.get(names[-1], [])
            col = sum(r["collision_rate"] for r in last) / max(len(last), 1)
            tout = sum(r["timeout_rate"] for r in last) / max(len(last), 1)
            label = f"{kind} {' / '.join(f'{x:g}' for x in levels[1:])}"
            print(f"| {label} | " + " | ".join(cells) + f" | {100 * col:.0f} / {100 * tout:.0f} % |")
        print()


if __name__ == "__main__":
    main(sys.argv[1])
