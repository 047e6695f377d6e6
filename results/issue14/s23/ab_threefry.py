"""Issue 14, session 23: the default config's training update with JAX's CPU lowering of the Threefry hash
(a rolled `fori_loop` of 5 x 4 rounds: a while loop of several thunks per random draw) against the unrolled
lowering JAX uses on every other platform (the same integer arithmetic: the same random bits). Both programs
compiled in one process and called alternately, each on its own runner.

    QUADJAX_PROGRAM_CACHE=0 python results/issue14/s23/ab_threefry.py taught|untaught [CALLS]
"""
from ab_common import alternate, compile_update  # this folder
from jax._src.interpreters import mlir
from jax._src.random import threefry2x32 as tf

progs = {"rolled": compile_update()}
mlir.register_lowering(tf.threefry2x32_p, tf._threefry2x32_lowering_rule, platform="cpu", inline=False)
progs["unrolled"] = compile_update()
alternate(progs)
