#!/usr/bin/env bash
# Prints the table of pretrained/README.md: for every shipped skill set, the command that made
# it, its I(Z; C) estimate and each skill's mean final CoM (direction and distance), measured
# now with `snn4hrl visit` (100 rollouts of 500 steps from the origin, seed 1).
# Usage: scripts/pretrained-table.sh [PRETRAINED_DIR] [SNN4HRL_BINARY]
set -euo pipefail
dir="${1:-pretrained}"
bin="${2:-target/release/snn4hrl}"
png="$(mktemp --suffix .png)"
trap 'rm -f "$png"' EXIT
echo "| skill set | made by | iterations | I(Z; C) (nats) | skills: direction and distance of the mean final CoM |"
echo "|---|---|---|---|---|"
for run in "$dir"/*/; do
  run="${run%/}"
  name="$(basename "$run")"
  if [ -f "$run/skillset.json" ]; then
    k="$(ls -d "$run"/policy* | wc -l)"
    cmd="snn4hrl multipolicy $("$bin" presets --of "$run/policy0") --k $k --out $dir/$name"
    ck="$run/policy0/checkpoint.json"
  else
    cmd="snn4hrl pretrain $("$bin" presets --of "$run") --out $dir/$name"
    ck="$run/checkpoint.json"
  fi
  iterations="$(sed -n 's/.*"iterations_done":\([0-9]*\).*/\1/p' "$ck")"
  out="$("$bin" visit "$run" --out "$png" 2>/dev/null)"
  mi="$(echo "$out" | sed -n 's/^I(Z; C) grid estimate (mesh [0-9.]*): \([0-9.]*\) nats.*/\1/p')"
  skills="$(echo "$out" | awk '$1 ~ /^[0-9]+$/ && NF >= 9 { d = $(NF-4); a = $(NF-3); sub(/°/, "", a); printf "%s%.0f° %.1f", sep, a, d; sep = " · " }')"
  echo "| \`$name\` | \`$cmd\` | $iterations | ${mi:-–} | $skills |"
done
