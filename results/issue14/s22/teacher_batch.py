"""The default config's teacher on one update's 512 labels (issue 14, session 22): 256 calls of 2 states (what the
rollout did) against one call of 512 and lax.map over chunks of 64 / 16, with the labels compared bitwise.

    QUADJAX_PROGRAM_CACHE=0 python results/issue14/s22/teacher_batch.py
"""
import pathlib
import sys

import jax
import jax.numpy as jnp
import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "s21"))
from teacher_micro import make_run, params, teacher, timeit


def make_batched(chunk):
    @jax.jit
    def run(st):
        pick = jnp.arange(512) % 256
        picked = jax.tree.map(lambda x: x[pick], st)
        if chunk == 512:
            lab = teacher(picked, params)
        else:
            pc = jax.tree.map(lambda x: x.reshape((512 // chunk, chunk, *x.shape[1:])), picked)
            lab = jax.lax.map(lambda s: teacher(s, params), pc).reshape((512, -1))
        return lab.sum(), lab.reshape((256, 2, -1))
    return run

med, mn, (s0, lab0) = timeit(make_run())
print("per-step 256x2", med, mn)
for chunk in (512, 64, 16):
    med, mn, (s1, lab1) = timeit(make_batched(chunk))
    print("batched", chunk, med, mn, "bitwise", bool(np.array_equal(np.asarray(lab0), np.asarray(lab1))),
          float(np.max(np.abs(np.asarray(lab0) - np.asarray(lab1)))))
