#!/usr/bin/env bash
# ES silence on uav_ugv, seed 0, at the paper's 15 M steps: the recorded population (256)
# and a quarter of it (64, four times the generations); then vq_k4 at 64.
set -euo pipefail
cd "$(dirname "$0")/../../.."
P=results/logs/cpu_20261225_es_silence_population/probe.py
for pop in 256 64; do
  .venv/bin/python "$P" "$pop" 15e6 silence | tee "results/logs/cpu_20261225_es_silence_population/pop${pop}_15M.log"
done
# the same seed's vq_k4 at population 64, against the recorded 256's
.venv/bin/python "$P" 64 15e6 vq_k4 | tee "results/logs/cpu_20261225_es_silence_population/pop64_15M_vq_k4.log"
