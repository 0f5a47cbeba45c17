#!/bin/bash
# Issue 18's crash reproduction: the suite's first files (tests/test_[a-e]*.py) under gdb (which
# turns ASLR off, so that a layout-dependent overrun repeats), RUNS times, stopping at the first
# crash; each log ends with the registers, the code around the faulting pc, the stack words, the
# mappings and every thread's backtrace (docs/issue18-crash.md reads one).
# usage: tools/crash_repro.sh TREE TAG RUNS   (TREE: a checkout, e.g. a git worktree of a commit)
# logs: /tmp/stress/TAG_N.log, summary in /tmp/stress/summary.txt
tree=$1; tag=$2; runs=$3
mkdir -p /tmp/stress
cd $tree
for i in $(seq 1 $runs); do
  PYTHONPATH=$PWD nice -n 19 gdb -q -batch -ex "handle SIGINT SIGPIPE SIGUSR1 SIGUSR2 nostop noprint" -ex run \
    -ex "info registers" -ex "x/24i \$pc-60" -ex "x/16gx \$rsp" -ex "info proc mappings" -ex "thread apply all bt 12" \
    --args ${PYTHON:-$tree/.venv/bin/python} -X faulthandler -m pytest -q -x -p no:cacheprovider tests/test_[a-e]*.py > /tmp/stress/${tag}_$i.log 2>&1
  if grep -q "SIGSEGV\|SIGABRT\|SIGBUS" /tmp/stress/${tag}_$i.log; then echo "$tag crash in run $i" >> /tmp/stress/summary.txt; break; fi
  echo "$tag run $i: $(grep -E 'passed|failed' /tmp/stress/${tag}_$i.log | tail -1)" >> /tmp/stress/summary.txt
done
