"""Parameters, env state and observation statistics after 2 taught and 1 untaught update of the default config
(seed 1), hashed: is the single-seed training program bitwise that of another checkout? (issue 14, session 21)

    QUADJAX_PROGRAM_CACHE=0 PYTHONPATH=<checkout> python results/issue14/s21/bitwise.py
"""

import hashlib

import jax
import numpy as np

import quadjax
from quadjax import ppo, scaling
from quadjax.config import default_config_path, load_yaml

config = load_yaml(default_config_path()).replace(seed=1)
trainer = ppo.make_trainer(config)
scaled = scaling.ScaledTrainer(trainer, 1, scaling.make_mesh(None))
runner = scaled.init()
for teach, n in ((True, 2), (False, 1)):
    step = scaled.compile_updates(runner, n, teach)
    runner, metrics = step(runner)
leaves = jax.tree.leaves(jax.device_get((runner.train_state.params, runner.env_state, runner.obs_norm)))
h = hashlib.sha256(b"".join(np.asarray(x).tobytes() for x in leaves)).hexdigest()[:16]
print(quadjax.__file__, "hash", h, "loss", np.asarray(metrics["loss_total"]).tolist())
