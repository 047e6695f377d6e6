"""Overlay several policies' robustness curves: success against each perturbation's level.

    python evaluate.py --suite robustness --policy runs/X --json rx.json        # one file per policy
    python scripts/plot_robustness.py shipped.json controller.json rx.json --out docs/figures/robustness.png

Files of the same policy (e.g. a suite run in parts with ``--only``) are merged; ``FILE=NAME`` names a line, and
files of one NAME that evaluate the same row (evaluation seeds, or the training seeds of one recipe) become
the line's mean with their range as a bar.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from quadjax.evaluation.robustness import plot


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("files", nargs="+", help="evaluate.py --suite robustness --json files")
    p.add_argument("--out", default="docs/figures/robustness.png")
    p.add_argument("--title", default="robustness")
    a = p.parse_args()
    results = {}
    for spec in a.files:
        f, _, name = spec.partition("=")
        data = json.loads(Path(f).read_text())
        if data.get("suite") != "robustness":
            raise SystemExit(f"{f}: not a --suite robustness result")
        results.setdefault(name or data["policy"], []).extend(data["rows"])
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    plot(results, a.out, title=a.title)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
