"""quadjax: JAX-native quadcopter path following and LiDAR collision avoidance (after Carlsen 2023).

Subpackages, each importing only from those before it: `quadjax.sim` (dynamics, path, controller, LiDAR),
`quadjax.worlds` (scenarios, generalisation families, perturbations), `quadjax.env` (the RL environment),
`quadjax.agents` (networks, planner, baselines), `quadjax.evaluation`, `quadjax.training`, `quadjax.policies`
(the shipped policies), `quadjax.export`, `quadjax.bench` and `quadjax.cli`.

Importing quadjax sets one XLA:CPU compile option before JAX starts its backend: it turns off XLA:CPU's YNNPACK
fusions, which run quadjax's many small reductions several times slower (about 1.7x on simulator and training;
`quadjax.runtime.xla_cpu`). It changes only CPU compilations, only of this process, and only when ``XLA_FLAGS``
does not already name the option; ``QUADJAX_XLA_DEFAULTS=0`` keeps JAX's defaults. Import quadjax before
computing anything with JAX, or the option cannot take effect (a warning says so).
"""

from quadjax.registry import register_action, register_encoder
from quadjax.runtime import xla_cpu as _xla_cpu

__version__ = "0.2.0"

#: Whether quadjax's XLA:CPU option is in effect for this process (`quadjax.runtime.xla_cpu.configure`).
XLA_CPU_CONFIGURED = _xla_cpu.configure()

__all__ = ["XLA_CPU_CONFIGURED", "__version__", "register_action", "register_encoder"]
