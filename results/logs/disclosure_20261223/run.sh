cd /work/main
R=".venv/bin/ratebound arena disclosure --out results/disclosure.json --replace"
for b in 0.003 0.3 0 1 0.001 0.01 0.03 0.1; do
  echo "== backdrive $b"; $R --arena bimanual_pc --set backdrive=$b --set proprio_noise=0.0001 --episodes 128
done
echo "== bimanual"; $R --arena bimanual --episodes 128
echo "== uav_ugv"; $R --arena uav_ugv --episodes 128
echo "== bimanual_pc 512"; $R --arena bimanual_pc --episodes 512
echo "== nf 0.01"; $R --arena bimanual_pc --set backdrive=0.01 --episodes 128
echo "== nf 0.1"; $R --arena bimanual_pc --set backdrive=0.1 --episodes 128
echo "== open"; $R --arena bimanual_pc --set partner_blind=false --episodes 128
echo "== bihumanoid"; $R --arena bihumanoid --episodes 128
echo DONE
