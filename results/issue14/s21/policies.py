"""Every retrained default-config policy of issue 14's learning checks, row by row (issue 14, session 21):
success on evaluation seeds 12345 / 31337 of each (code, training seed), and per code the mean over its policies.

    python results/issue14/s21/policies.py

Codes: session 15's end (77eda32, before issue 14), session 19's (eb6b4d2: its learning check), cb66280 (session
19's end, retrained in session 21), session 20's end (e2025c0; its seeds 1-3 trained in session 20, 4-5 in 21).
"""

from __future__ import annotations

import json
from pathlib import Path

R = Path(__file__).resolve().parents[2]
EVAL_SEEDS = (12345, 31337)
RUNS = {  # code -> {training seed: file pattern with {e} for the evaluation seed}
    "s15 (77eda32)": {s: f"issue11/s15/sphdh{s}_all_s{{e}}.json" for s in (1, 2, 3)},
    "s19 (eb6b4d2)": {s: f"issue14/s19/s19_s{s}_all_s{{e}}.json" for s in (1, 2, 3)},
    "cb66280": {s: f"issue14/s21/cb66280_s{s}_all_s{{e}}.json" for s in (3, 4)},
    "s20 (e2025c0)": {**{s: f"issue14/s20/s20_s{s}_all_s{{e}}.json" for s in (1, 2, 3)},
                      **{s: f"issue14/s21/e2025c0_s{s}_all_s{{e}}.json" for s in (4, 5)}},
}


def success(path: Path) -> dict[str, float]:
    data = json.loads(path.read_text())
    data = data["rows"] if isinstance(data, dict) and "rows" in data else data
    return {r["scenario"]: r["success_rate"] for r in data}


def main() -> None:
    table: dict[str, dict[int, list[dict[str, float]]]] = {}
    for code, seeds in RUNS.items():
        for seed, pattern in seeds.items():
            files = [R / pattern.format(e=e) for e in EVAL_SEEDS]
            if all(f.exists() for f in files):
                table.setdefault(code, {})[seed] = [success(f) for f in files]
    rows = list(next(iter(next(iter(table.values())).values()))[0])
    for code, seeds in table.items():
        print(f"\n{code}: training seeds {sorted(seeds)}")
        print("| scenario | " + " | ".join(f"seed {s}" for s in seeds) + " | mean |")
        print("|---|" + "---|" * (len(seeds) + 1))
        for row in rows:
            cells = [f"{a[row]:.2f} / {b[row]:.2f}" for a, b in seeds.values()]
            mean = sum(a[row] + b[row] for a, b in seeds.values()) / (2 * len(seeds))
            print(f"| {row} | " + " | ".join(cells) + f" | {mean:.3f} |")
    print("\ndead_end escaped (success > 0.5 on both evaluation seeds), by code:")
    for code, seeds in table.items():
        ok = [s for s, (a, b) in seeds.items() if a["dead_end"] > 0.5 and b["dead_end"] > 0.5]
        print(f"  {code}: {len(ok)} of {len(seeds)} (seeds {sorted(ok)})")


if __name__ == "__main__":
    main()
