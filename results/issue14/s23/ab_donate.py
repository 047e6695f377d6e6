"""Issue 14, session 23: the default config's training update compiled with and without donating the runner
state (``donate_argnums=0``), in one process, called alternately (each side carries its own runner).

    QUADJAX_PROGRAM_CACHE=0 python results/issue14/s23/ab_donate.py taught|untaught [CALLS]
"""
from ab_common import alternate, compile_update  # this folder

alternate({"keep": compile_update(), "donate": compile_update(donate_argnums=0)})
