"""Session 18's seed-1 run (runs/s18_s1, default config, this session's code) against session 15's seed-1 run of
the same config (results/issue11/s15/sphdh1_all_s*.json): success / collision per scenario, both evaluation
seeds (issue 14's learning check). python results/issue14/s18/compare_rows.py [NEW_PATTERN [TRAIN_SEED]]
(NEW_PATTERN, relative to results/, default issue14/s18/s18_s1_all_s{seed}.json; session 19's runs:
issue14/s19/s19_s1_all_s{seed}.json, and issue14/s19/s19_s2_all_s{seed}.json 2 for training seed 2 against
session 15's seed 2)"""

import json
import sys
from pathlib import Path

R = Path(__file__).resolve().parents[3] / "results"
for seed in (12345, 31337):
    train_seed = sys.argv[2] if len(sys.argv) > 2 else "1"
    old = json.loads((R / f"issue11/s15/sphdh{train_seed}_all_s{seed}.json").read_text())
    pattern = sys.argv[1] if len(sys.argv) > 1 else "issue14/s18/s18_s1_all_s{seed}.json"
    new = json.loads((R / pattern.format(seed=seed)).read_text())
    print(f"evaluation seed {seed}: scenario success old / new (collision old / new)")
    rows = lambda d: {r["scenario"]: r for r in (d["rows"] if isinstance(d, dict) and "rows" in d else d)}  # noqa: E731
    o, n = rows(old), rows(new)
    for name in o:
        if name in n:
            print(f"  {name:12s} {o[name]['success_rate']:.2f} / {n[name]['success_rate']:.2f}"
                  f"  ({o[name]['collision_rate']:.2f} / {n[name]['collision_rate']:.2f})")
