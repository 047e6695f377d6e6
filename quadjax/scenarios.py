"""Short public name of `quadjax.worlds.scenarios` (``quadjax.scenarios.named_spec``, ``SCENARIOS``, ...)."""

from quadjax.worlds.scenarios import *  # noqa: F403
