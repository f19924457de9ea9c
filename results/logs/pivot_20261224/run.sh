#!/bin/bash
while ! grep -q ALLDONE /tmp/lislog/run.log; do sleep 10; done
cd /tmp/meas2
run() {
  echo "== $(date -u +%H:%M:%S) $*" >> /tmp/pivlog/run.log
  PYTHONPATH=/tmp/meas2 /work/main/.venv/bin/python -m empirics.cli arena pivot "$@" --train-episodes 64 --episodes 256 --out /tmp/pivot.json >> /tmp/pivlog/run.log 2>&1
  echo "rc $? $(date -u +%H:%M:%S)" >> /tmp/pivlog/run.log
}
N="--set proprio_noise=0.0001"
run --arena bimanual_pc
run --set backdrive=0.003 $N
run --set backdrive=0.3 $N
run --set backdrive=1 $N
run --set backdrive=0 $N
run --arena bimanual
echo ALLDONE >> /tmp/pivlog/run.log
