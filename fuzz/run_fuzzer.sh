#!/usr/bin/env bash
# run_fuzzer.sh FUZZER NAME CORPUS_DIR SOURCE_DIR SECONDS
# Seeds CORPUS_DIR from the repository (config files for `config`, scenarios for `scenario`, the
# frames of the default map for `codec`), then fuzzes for SECONDS. A crash leaves crash-* in the
# working directory; keep it under fuzz/regressions/NAME/ once fixed.
set -euo pipefail
fuzzer=$1 name=$2 corpus=$3 src=$4 seconds=$5
mkdir -p "$corpus"
case $name in
  config) cp -f "$src"/config/*.yaml "$corpus"/ ;;
  scenario) cp -f "$src"/config/scenarios/*.yaml "$src"/config/scenarios/faults/*.yaml "$corpus"/ ;;
  codec) cp -f "$src"/fuzz/seeds/codec/* "$corpus"/ ;;
esac
cd "$(dirname "$corpus")"
exec "$fuzzer" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
  -dict="$src/fuzz/$name.dict" "$corpus" 2>&1
