#!/bin/bash
cd <clean worktree of the measured commit>
run() {
  echo "== $(date -u +%H:%M:%S) $*" >> /tmp/tourlog/run.log
  PYTHONPATH=<clean worktree of the measured commit> /work/main/.venv/bin/python -m empirics.cli arena tour "$@" --train-episodes 64 --episodes 256 --out /tmp/tour.json >> /tmp/tourlog/run.log 2>&1
  echo "rc $? $(date -u +%H:%M:%S)" >> /tmp/tourlog/run.log
}
N="--set proprio_noise=0.0001"
run --arena bimanual_pc
run --set backdrive=0.003 $N
run --set backdrive=0.3 $N
run --set backdrive=1 $N
run --set backdrive=0 $N
run --arena bimanual
echo ALLDONE >> /tmp/tourlog/run.log
