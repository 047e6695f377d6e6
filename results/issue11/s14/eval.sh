#!/bin/bash
# usage: results/issue11/s14/eval.sh RUN_DIR NAME SEED [SEED ...]: session 10's seven-row evaluation, files here.
OUT=results/issue11/s14 exec "$(dirname "$0")/../s10/eval.sh" "$@"
