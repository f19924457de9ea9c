#!/bin/bash
cd /tmp/meas
run() {
  echo "== $(date -u +%H:%M:%S) $*" >> /tmp/lislog/run.log
  PYTHONPATH=/tmp/meas /work/main/.venv/bin/python -m empirics.cli arena listening "$@" --train-episodes 128 --episodes 256 --out /tmp/listening2.json >> /tmp/lislog/run.log 2>&1
  echo "rc $? $(date -u +%H:%M:%S)" >> /tmp/lislog/run.log
}
N="--set proprio_noise=0.0001"
run --set backdrive=0.003 $N
run --set backdrive=0.3 $N
run --arena bimanual
run --arena bimanual_pc
run --set backdrive=0 $N
run --set backdrive=1 $N
echo ALLDONE >> /tmp/lislog/run.log
#!/bin/bash
while ! grep -q ALLDONE /tmp/pivlog/run.log; do sleep 10; done
cd /tmp/meas3
echo "== $(date -u +%H:%M:%S) --arena bimanual_pc --replace (at 56fc1ff: the fixed guess kept on a tie)" >> /tmp/lislog/run.log
PYTHONPATH=/tmp/meas3 /work/main/.venv/bin/python -m empirics.cli arena listening --arena bimanual_pc --train-episodes 128 --episodes 256 --out /tmp/listening2.json --replace >> /tmp/lislog/run.log 2>&1
echo "rc $? $(date -u +%H:%M:%S)" >> /tmp/lislog/run.log
echo ALLDONE3 >> /tmp/lislog/run.log
