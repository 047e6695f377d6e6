"""train.py (the command line of `quadjax.training.run`) loaded once as a module for the tests that call its `main`."""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
SMOKE = REPO / "configs" / "smoke.yaml"

_spec = importlib.util.spec_from_file_location("train_script", REPO / "train.py")
train_script = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(train_script)


#: Whether the suite compiles as production does (``QUADJAX_TEST_BACKEND_OPT=default``, tests/conftest.py). Two
#: different programs of the same computation (one update per call vs a scan of updates) round alike only then.
PRODUCTION_COMPILER = os.environ.get("QUADJAX_TEST_BACKEND_OPT") == "default"


def assert_same_numbers(actual, desired, err_msg: str = "") -> None:
    """Bit-identical with the production compiler; within float32 rounding (rtol 1e-5) with the suite's faster
    test compiler, whose code generation may round two programs of one computation differently."""
    if PRODUCTION_COMPILER:
        np.testing.assert_array_equal(actual, desired, err_msg=err_msg)
    else:
        np.testing.assert_allclose(actual, desired, rtol=1e-5, atol=1e-6, err_msg=err_msg)
