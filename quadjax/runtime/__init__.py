"""Runtime helpers below everything else: the XLA:CPU option set on import, a vmap-friendly cond, device meshes
and the on-disk cache of traced programs."""
