"""Issue 14, session 23: record of a probe that needs a temporary change (concat_probe.diff, applied to a
worktree of 322f4b1's quadjax/ppo.py): the taught minibatch's distillation term on the ring's 512 samples read
from one network call on minibatch + ring samples concatenated instead of a second actor call.

    cd WORKTREE && PYTHONPATH=WORKTREE QUADJAX_PROGRAM_CACHE=0 python ab_concat_probe.py CALLS
"""
import sys

sys.argv = [sys.argv[0], "taught", sys.argv[1] if len(sys.argv) > 1 else "8"]
sys.path.insert(0, "/work/main/results/issue14/s23")
import ab_common  # noqa: E402

from quadjax import ppo  # noqa: E402

ppo.CONCAT_REPLAY = False
progs = {"two passes": ab_common.compile_update()}
ppo.CONCAT_REPLAY = True
progs["one pass"] = ab_common.compile_update()
ab_common.alternate(progs)
