"""Training success per window of 100 updates of every retrained default-config run (issue 14, session 21):

    python results/issue14/s21/curves.py > results/issue14/s21/curves.txt
"""

from __future__ import annotations

import json
from pathlib import Path

R = Path(__file__).resolve().parents[2]
RUNS = {
    **{f"s15 s{s}": f"issue11/s15/sphdh_s{s}_run" for s in (1, 2, 3)},
    **{f"s20 s{s}": f"issue14/s20/s20_s{s}_run" for s in (1, 2, 3)},
    **{f"s20 s{s}": f"issue14/s21/e2025c0_s{s}_run" for s in (4, 5)},
    **{f"cb s{s}": f"issue14/s21/cb66280_s{s}_run" for s in (3, 4)},
}

print("training success rate per window of 100 updates (episodes finished in the window), by run (code, training seed)")
print("| run | " + " | ".join(f"{lo}-{lo + 100}" for lo in range(0, 800, 100)) + " |")
print("|---|" + "---|" * 8)
for name, d in RUNS.items():
    rs = [json.loads(line) for line in (R / d / "metrics.jsonl").read_text().splitlines()]
    cells = []
    for lo in range(0, 800, 100):
        w = [r for r in rs if lo < r["update"] <= lo + 100 and r.get("success_rate") is not None and r.get("episodes")]
        eps = sum(r["episodes"] for r in w)
        cells.append(f"{sum(r['success_rate'] * r['episodes'] for r in w) / eps:.2f}" if eps else "-")
    print(f"| {name} | " + " | ".join(cells) + " |")
