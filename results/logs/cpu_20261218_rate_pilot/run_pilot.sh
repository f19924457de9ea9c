#!/bin/bash
cd /work/main
for C in silence vq_k2 vq_k4 vq_k8 vq_k16; do
  echo "=== $C $(date -u +%T)"
  .venv/bin/ratebound train --arena bimanual --condition $C --seeds 8 --steps 1000000 --spec cpu_rate_1M \
     --checkpoint-dir /tmp/ck_rate --ledger /tmp/s20/rate.jsonl > /tmp/s20/rate_$C.log 2>&1
  echo "=== $C done rc=$? $(date -u +%T)"
done
