#!/bin/bash
# Issue 18: crash_repro.sh's run (tests/test_[a-e]*.py under gdb, ASLR off) with hardware
# watchpoints on the saved registers of every kernel frame of the two height-field agreement
# tests (tools/crash_watch/gdb_watch.py): a write to them from the kernel's own code stops the
# run; /tmp/stress/TAG_events.txt then holds the registers and the code around that write.
# usage: tools/crash_watch.sh TREE TAG   (TREE: a checkout, e.g. a git worktree of 69a83ef)
tree=$1; tag=$2
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p /tmp/stress
cd $tree
CRASH18_EVENTS=/tmp/stress/${tag}_events.txt PYTHONPATH=$PWD:$here/crash_watch nice -n 19 gdb -q -batch \
    -ex "handle SIGINT SIGPIPE SIGUSR1 SIGUSR2 nostop noprint" -x $here/crash_watch/gdb_watch.py -ex run \
    -ex "info registers" -ex "x/40i \$pc-120" -ex "x/16gx \$rsp" -ex "thread apply all bt 6" \
    --args ${PYTHON:-$tree/.venv/bin/python} -X faulthandler -m pytest -q -x -p no:cacheprovider -p crash18mark \
    tests/test_[a-e]*.py > /tmp/stress/${tag}.log 2>&1
echo "$tag: $(grep -E 'passed|failed|SIGSEGV' /tmp/stress/${tag}.log | tail -1)" >> /tmp/stress/summary.txt
