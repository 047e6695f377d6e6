"""quadjax: JAX-native quadcopter path following and LiDAR collision avoidance (after Carlsen 2023).

Importing the package sets one XLA:CPU compile option before JAX starts its backend (`quadjax.xla_cpu`:
no YNNPACK fusions; about 1.7x on simulator and training); ``QUADJAX_XLA_DEFAULTS=0`` keeps JAX's defaults.
"""

from quadjax import xla_cpu as _xla_cpu

__version__ = "0.1.0"

#: Whether quadjax's XLA:CPU option is in effect for this process (`quadjax.xla_cpu.configure`).
XLA_CPU_CONFIGURED = _xla_cpu.configure()
