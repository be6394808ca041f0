#!/usr/bin/env bash
# Two Ray nodes on one machine: flights per second of the Monte-Carlo study (Lu III, N randomised
# climbs) on the local backend, then on a Ray cluster of 1 and of 2 single-CPU nodes, with the cost
# of an empty task. Run from the repository root:  bash docs/distributed/two_node.sh [N]
# Writes the transcript to docs/distributed/two_node.txt. The Ray processes are started with
# --block in the background and stopped by their own pids (other Ray instances are left alone).
set -euo pipefail
N=${1:-10000}
PY=${PY:-.venv/bin/python}
RAY=${RAY:-.venv/bin/ray}
PORT=${PORT:-6390}
ADDR=127.0.0.1:$PORT
OUT=${OUT:-docs/distributed/two_node.txt}
# `ray start` turns on Ray's token authentication (the token is in ~/.ray/auth_token); drivers
# joining the cluster send it in token mode.
export RAY_USAGE_STATS_ENABLED=0 RAY_AUTH_MODE=token
# A fresh machine has no token yet: make one (it stays in ~/.ray/auth_token for the nodes to share).
[ -n "${RAY_AUTH_TOKEN:-}" ] || [ -s "$HOME/.ray/auth_token" ] || $RAY get-auth-token --generate >/dev/null
pids=()
cleanup() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; wait 2>/dev/null || true; }
trap cleanup EXIT
wait_cpus() {  # until the cluster at $ADDR has $1 CPUs
  for _ in $(seq 60); do
    c=$($PY -c "import ray,logging; ray.init(address='$ADDR', logging_level=logging.ERROR); print(int(ray.cluster_resources().get('CPU', 0)))" 2>/dev/null | tail -1 || echo 0)
    [ "$c" = "$1" ] && return 0
    sleep 1
  done
  echo "cluster did not reach $1 CPUs" >&2; return 1
}
exec > >(tee "$OUT")  # the transcript (a pipe into tee would run the steps in a subshell)
{
  echo "# $(date -u +%FT%TZ)  $(nproc) cores, $(uname -m), ray $($PY -c 'import ray; print(ray.__version__)'), N = $N"
  echo "\$ lucontrol report ray-scaling --n $N                  # local backend"
  $PY -m benchmarks.cli report ray-scaling --n "$N"
  echo "\$ ray start --head --port $PORT --num-cpus 1 --include-dashboard false --block &"
  $RAY start --head --port "$PORT" --num-cpus 1 --include-dashboard false --block >/dev/null 2>&1 &
  pids+=($!)
  wait_cpus 1
  echo "\$ lucontrol report ray-scaling --n $N --address $ADDR  # 1 node, 1 worker"
  $PY -m benchmarks.cli report ray-scaling --n "$N" --address "$ADDR"
  echo "\$ ray start --address $ADDR --num-cpus 1 --block &  # second node"
  $RAY start --address "$ADDR" --num-cpus 1 --block >/dev/null 2>&1 &
  pids+=($!)
  wait_cpus 2
  echo "\$ lucontrol report ray-scaling --n $N --address $ADDR  # 2 nodes, 2 workers"
  $PY -m benchmarks.cli report ray-scaling --n "$N" --address "$ADDR"
  echo "\$ lucontrol montecarlo --n 1000 --backend ray --address $ADDR --json"
  $PY -m benchmarks.cli montecarlo --n 1000 --backend ray --address "$ADDR" --json 2>/dev/null
}
