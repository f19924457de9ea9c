#!/bin/bash
cd /work/main
for C in silence vq_k4 engineered; do
  echo "=== $C $(date -u +%T)"
  .venv/bin/ratebound train --arena bimanual --condition $C --seeds 8 --steps 1000000 --spec cpu_open_1M \
     --arena-set partner_blind=false \
     --checkpoint-dir /tmp/ck_open --ledger /tmp/s21/open.jsonl > /tmp/s21/train_$C.log 2>&1
  echo "=== $C done rc=$? $(date -u +%T)"
done
