"""Regression: a few fixed episodes of the thesis's controller and of the shipped policy give the outcomes
recorded in tests/data/regression_episodes.json (written by scripts/regression_episodes.py before the
refactors of issue 12). A change that is meant to change results regenerates the file and says so."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("regression_episodes", REPO / "scripts" / "regression_episodes.py")
regression = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(regression)


def test_fixed_episodes_reproduce_the_recorded_outcomes():
    expected = json.loads((REPO / "tests" / "data" / "regression_episodes.json").read_text())
    got = regression.outcomes()
    assert set(got) == set(expected)
    for case, rows in expected.items():
        for key, values in rows.items():
            if key in ("success", "collision", "sim_steps"):  # discrete: exactly
                np.testing.assert_array_equal(got[case][key], values, err_msg=f"{case} {key}")
            else:  # float32 rounding between differently compiled programs
                np.testing.assert_allclose(got[case][key], values, rtol=1e-4, atol=1e-5, err_msg=f"{case} {key}")
