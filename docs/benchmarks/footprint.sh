#!/usr/bin/env bash
# The memory table of history.md: runs `swarm run --agents N` and, once every agent
# process is up, samples what the swarm holds in /dev/shm and the agents' mean RSS and PSS.
#   docs/benchmarks/footprint.sh 4 16 64      (after `cargo build --release`)
set -euo pipefail
swarm="$(cd "$(dirname "$0")/../.." && pwd)/target/release/swarm"
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
for n in "$@"; do
  "$swarm" run --agents "$n" --out "$out/run$n" > "$out/run$n.log" 2>&1 &
  run=$!
  for _ in $(seq 1 100); do
    sleep 0.1
    if [ "$(pgrep -c -x agent || true)" -ge "$n" ]; then
      sleep 0.5
      reserved=$(find /dev/shm -maxdepth 1 -type f -printf "%s\n" | awk '{s+=$1} END {print int(s/1e6)}')
      resident=$(du -sk /dev/shm | awk '{print int($1/1000)}')
      rss=$(for p in $(pgrep -x agent); do awk '/VmRSS/{print $2}' "/proc/$p/status"; done | awk '{s+=$1;n++} END {print int(s/n/1000)}')
      pss=$(for p in $(pgrep -x agent); do awk '/^Pss:/{s+=$2} END{print s}' "/proc/$p/smaps_rollup"; done | awk '{s+=$1;n++} END {print int(s/n/1000)}')
      echo "agents=$n shm_reserved_MB=$reserved shm_resident_MB=$resident agent_rss_MB=$rss agent_pss_MB=$pss"
      break
    fi
  done
  wait "$run"
done
