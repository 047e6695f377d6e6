"""The project's error for bad input: `ConfigError`, raised before anything is traced or compiled.

Its own module so that low-level modules (`quadjax.runtime.devices`) can raise it without importing the training config
(`quadjax.training.config` re-exports it, where it is usually caught).
"""

from __future__ import annotations


class ConfigError(ValueError):
    """A configuration problem; the message names every offending field."""
