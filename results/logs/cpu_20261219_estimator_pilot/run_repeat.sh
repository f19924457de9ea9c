#!/bin/bash
# Same command twice in fresh processes on this host: are the per-seed outcomes bit-identical?
cd /work/main
for R in a b; do
  echo "=== repeat $R $(date -u +%T)"
  .venv/bin/ratebound train --arena bimanual --condition rial --seeds 2 --steps 65536 --spec cpu_repeat \
     --checkpoint-dir /tmp/ck_rep_$R --ledger /tmp/s23/repeat_$R.jsonl > /tmp/s23/repeat_$R.log 2>&1
  echo "=== repeat $R done rc=$? $(date -u +%T)"
done
