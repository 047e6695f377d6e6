"""Issue 14, session 23: what JAX's full tracebacks in MLIR locations (``jax_include_full_tracebacks_in_locations``,
True by default in jax 0.10.2, up to ``jax_traceback_in_locations_limit`` = 100 frames per operation) cost in
tracing, lowering and XLA compilation of one training update, and whether the compiled program is the same.

    QUADJAX_PROGRAM_CACHE=0 python results/issue14/s23/locations_probe.py true|false [CONFIG] [-O0]

CONFIG defaults to configs/smoke.yaml; -O0 adds the test suite's LLVM flag. No compilation cache is used.
"""
import hashlib
import os
import sys

if "-O0" in sys.argv:
    os.environ["XLA_FLAGS"] = (os.environ.get("XLA_FLAGS", "") + " --xla_backend_optimization_level=0").strip()
import re  # noqa: E402
import time  # noqa: E402

import jax  # noqa: E402

from quadjax import ppo  # noqa: E402
from quadjax.config import load_yaml  # noqa: E402

full = sys.argv[1] == "true"
args = [a for a in sys.argv[2:] if not a.startswith("-")]
jax.config.update("jax_include_full_tracebacks_in_locations", full)
config = load_yaml(args[0] if args else "configs/smoke.yaml")
trainer = ppo.make_trainer(config)
runner = jax.jit(trainer.init)(jax.random.PRNGKey(0))
t0 = time.perf_counter()
traced = jax.jit(lambda r, p: trainer.update(r, p)).trace(runner, trainer.env_params)
t1 = time.perf_counter()
lowered = traced.lower()
t2 = time.perf_counter()
compiled = lowered.compile()
t3 = time.perf_counter()
text = compiled.as_text()
body = "\n".join(line for line in text.splitlines() if "metadata=" not in line and not re.match(r"^\d+ ", line))
out = compiled(runner, trainer.env_params)
digest = hashlib.sha256(b"".join(bytes(memoryview(jax.device_get(x))) for x in jax.tree.leaves(out))).hexdigest()
print(f"full tracebacks {full}: trace {t1 - t0:.2f} s, lower {t2 - t1:.2f} s, compile {t3 - t2:.2f} s; "
      f"StableHLO {len(lowered.as_text(debug_info=True)) / 1e6:.1f} MB; result sha256 {digest[:16]}")
