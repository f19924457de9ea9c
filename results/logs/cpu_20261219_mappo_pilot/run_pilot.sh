#!/bin/bash
cd /work/main
for C in vq_k4 silence; do
  echo "=== $C $(date -u +%T)"
  .venv/bin/ratebound train --arena bimanual --condition $C --seeds 8 --steps 1000000 --spec cpu_mappo_1M \
     --critic mappo --checkpoint-dir /tmp/ck_mappo --ledger /tmp/s23m/mappo.jsonl > /tmp/s23m/train_$C.log 2>&1
  echo "=== $C done rc=$? $(date -u +%T)"
done
