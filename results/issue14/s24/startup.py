"""Issue 14, session 24: train.py's time to its first update on a warm cache, base and head alternately.

    python results/issue14/s24/startup.py BASE_TREE HEAD_TREE ROUNDS

Each side's cache is filled by one start-up first (not counted); `scripts/bench_compare.py`'s `startup_s`.
"""
import statistics
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[3] / "scripts"))
from bench_compare import startup_s  # noqa: E402

base, head, rounds = Path(sys.argv[1]), Path(sys.argv[2]), int(sys.argv[3])
with tempfile.TemporaryDirectory() as tmp:
    times = {"base": [], "head": []}
    for name, tree in (("base", base), ("head", head)):
        startup_s(tree, Path(tmp) / f"cache_{name}")
    for r in range(rounds):
        for name, tree in (("base", base), ("head", head)):
            times[name].append(startup_s(tree, Path(tmp) / f"cache_{name}"))
            print(f"round {r + 1} {name}: {times[name][-1]:.1f} s", flush=True)
    print({k: round(statistics.median(v), 1) for k, v in times.items()})
