"""Issue 14, session 23: the default config's training update against the same config with some fields
changed (a speed probe for changes of numerics that would need a learning check), compiled in one process and
called alternately, each on its own runner. The changed fields must leave the environment as it is.

    QUADJAX_PROGRAM_CACHE=0 python results/issue14/s23/ab_config.py taught|untaught CALLS FIELD=VALUE ...

e.g. ``num_minibatches=4`` (minibatches of 4,096 instead of 2,048). VALUE is read as YAML.
"""
import sys

import jax
import yaml
from ab_common import alternate, compile_update, config, scaled, teach  # this folder

from quadjax import ppo, scaling

changes = {k: yaml.safe_load(v) for k, v in (a.split("=", 1) for a in sys.argv[3:])}
trainer = ppo.make_trainer(config.replace(**changes))
other = scaling.ScaledTrainer(trainer, 1, scaling.make_mesh(None))
runner = jax.block_until_ready(other.init())
update = trainer.update if teach else trainer.update_untaught
changed = jax.jit(lambda r, p: update(r, p)).lower(runner, scaled.env_params).compile(), runner
alternate({"default": compile_update(), str(changes): changed}, compare=False)
