"""A/B of the teacher labels (issue 14, session 21): `teacher_micro.py` timed in the checkout on PYTHONPATH (median
and min of 5 calls, twice), its labels saved to /tmp/teacher_labels_TAG.npy for a bitwise comparison:

    PYTHONPATH=/tmp/wt_base python results/issue14/s21/teacher_ab.py old
    PYTHONPATH=$PWD python results/issue14/s21/teacher_ab.py new
    python -c "import numpy as n; print(n.array_equal(n.load('/tmp/teacher_labels_old.npy'),
               n.load('/tmp/teacher_labels_new.npy')))"
"""

from __future__ import annotations

import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).parent))
from teacher_micro import make_run, timeit  # noqa: E402

import quadjax  # noqa: E402

tag = sys.argv[1]
for _ in range(2):
    med, low, out = timeit(make_run())
    print(tag, quadjax.__file__, f"median {med * 1e3:.1f} ms min {low * 1e3:.1f} ms per 256 teacher calls")
np.save(f"/tmp/teacher_labels_{tag}.npy", np.asarray(out[1]))
