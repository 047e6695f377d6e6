"""Regression: a few fixed episodes of the thesis's controller and of the shipped policy give the outcomes
recorded in tests/data/regression_episodes.json (written by scripts/regression_episodes.py). A change that is
meant to change results regenerates the file and says so."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("regression_episodes", REPO / "scripts" / "regression_episodes.py")
regression = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(regression)


RTOL = {"shipped_expert": 2e-2}


def test_fixed_episodes_reproduce_the_recorded_outcomes():
    expected = json.loads((REPO / "tests" / "data" / "regression_episodes.json").read_text())
    got = regression.outcomes()
    assert set(got) == set(expected)
    # XLA compiles for the host CPU, and a CPU without AVX-512 (an AMD EPYC development machine)
    # rounds some float32 operations differently from the one the file was recorded on: over an episode of
    # ~28,000 simulation steps that moves a return by up to 3.4e-4 (relative) and an episode's length by one
    # step, on the unchanged commit as well. The outcomes must match exactly, the rest to 1e-3, and to 2e-2 for the
    # shipped default (trained in wind, it turns more sharply: its episodes under LLVM -O0 and -O2 differ by up to
    # 0.5 % in APE): a change that alters behaviour moves them far more. For the shipped default the tolerance is
    # also relative to the largest value of the row: its reward's penalties nearly cancel in some episodes (a return
    # of -5 beside others of -300).
    for case, rows in expected.items():
        for key, values in rows.items():
            if key in ("success", "collision"):  # discrete outcomes: exactly
                np.testing.assert_array_equal(got[case][key], values, err_msg=f"{case} {key}")
            else:  # float32 rounding between differently compiled programs and CPUs
                rtol = RTOL.get(case, 1e-3)
                atol = rtol * float(np.max(np.abs(values))) if case in RTOL else 1e-5
                np.testing.assert_allclose(got[case][key], values, rtol=rtol, atol=atol, err_msg=f"{case} {key}")
