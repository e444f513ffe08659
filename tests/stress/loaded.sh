#!/usr/bin/env bash
# The suite's verdict must not depend on the machine: `make test` on one core, then with
# both cores kept busy by a CPU hog this script starts and stops. Prints each run's verdict
# and time; exits non-zero if either run failed. Run from the repo's root:
#   bash tests/stress/loaded.sh
set -uo pipefail
cd "$(dirname "$0")/../.."
hogs=()
stop_hogs() {
    for pid in "${hogs[@]:-}"; do [ -n "$pid" ] && kill "$pid" 2>/dev/null; done
    hogs=()
}
trap stop_hogs EXIT INT TERM

run() {  # run NAME COMMAND...: the verdict and the wall time
    local name=$1; shift
    local start=$SECONDS
    if "$@"; then verdict=passed; else verdict=FAILED; fi
    echo "loaded.sh: $name: make test $verdict in $((SECONDS - start)) s"
    [ "$verdict" = passed ]
}

status=0
run "one core (taskset -c 0)" taskset -c 0 make test || status=1
for _ in $(seq "$(nproc)"); do
    python3 -c 'while True: pass' &
    hogs+=($!)
done
run "beside a CPU hog on each of $(nproc) cores" make test || status=1
stop_hogs
exit $status
