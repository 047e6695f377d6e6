"""Deployment: a trained policy's deterministic actor as ONNX or as NumPy weights with a dependency-free forward.

``python -m quadjax.export SOURCE --format onnx|numpy --out PATH`` (or ``quadjax-export``); the writer is
`quadjax.export.writer`, the NumPy runtime a flight computer can run `quadjax.export.numpy_policy`.
"""

from quadjax.export.writer import FORMATS, ExportError, actor_weights, export, fly_host_policy, main

__all__ = ["FORMATS", "ExportError", "actor_weights", "export", "fly_host_policy", "main"]
