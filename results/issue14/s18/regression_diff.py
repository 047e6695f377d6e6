"""Largest relative difference of each regression-episode figure from tests/data/regression_episodes.json
(issue 14, session 18): python results/issue14/s18/regression_diff.py"""

import importlib.util
import json
from pathlib import Path

import numpy as np

import quadjax

REPO = Path(__file__).resolve().parents[3]
spec = importlib.util.spec_from_file_location("regression_episodes", REPO / "scripts" / "regression_episodes.py")
mod = importlib.util.module_from_spec(spec)
spec.loader.exec_module(mod)
expected = json.loads((REPO / "tests" / "data" / "regression_episodes.json").read_text())
got = mod.outcomes()
print("flag", quadjax.XLA_CPU_CONFIGURED)
for case, rows in expected.items():
    for key, values in rows.items():
        a, b = np.asarray(got[case][key], float), np.asarray(values, float)
        print(case, key, "max rel", float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-9))))
