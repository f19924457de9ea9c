#!/bin/bash
cd /work/main
for C in rial stdru_b2 engineered; do
  echo "=== $C $(date -u +%T)"
  .venv/bin/ratebound train --arena bimanual --condition $C --seeds 8 --steps 1000000 --spec cpu_est_1M \
     --checkpoint-dir /tmp/ck_est --ledger /tmp/s23/est.jsonl > /tmp/s23/train_$C.log 2>&1
  echo "=== $C done rc=$? $(date -u +%T)"
done
