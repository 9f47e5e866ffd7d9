#!/usr/bin/env bash
# posetree-broker and posetreed --replica-of from the command line: a replica set answers the CLI
# (with --attempts), and the options that would expose the back end or the link are refused with
# a message naming the option.
# usage: cli_broker_test.sh POSETREED POSETREE_BROKER POSETREE INDEX
set -euo pipefail
posetreed=$1 broker=$2 posetree=$3 index=$4
work=$(mktemp -d)
pids=()
trap 'for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
refused() {  # PATTERN COMMAND...: the command exits non-zero and says PATTERN
  local pattern=$1
  shift
  if "$@" > "$work/out" 2>&1; then fail "accepted: $*"; fi
  grep -q -- "$pattern" "$work/out" || fail "$* did not say '$pattern': $(cat "$work/out")"
}

refused '--curve-server-key' "$broker" --bind 'tcp://0.0.0.0:*' --backend 'tcp://127.0.0.1:*'
refused '--replica-keys' "$broker" --backend 'tcp://0.0.0.0:*' --bind 'tcp://127.0.0.1:*'
refused 'needs --curve-server-key' "$broker" --replica-keys /nonexistent
refused 'excludes' "$posetreed" --index "$index" --replica-of tcp://127.0.0.1:1 --bind tcp://127.0.0.1:2
refused '--broker-public' "$posetreed" --index "$index" --replica-of tcp://10.1.2.3:5731
refused 'go together' "$posetreed" --index "$index" --replica-of tcp://127.0.0.1:1 --broker-public x

"$broker" --bind 'tcp://127.0.0.1:*' --backend 'tcp://127.0.0.1:*' --ready-file "$work/broker" \
  > "$work/broker.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do [ -s "$work/broker" ] && break; sleep 0.1; done
[ -s "$work/broker" ] || fail "posetree-broker did not start: $(cat "$work/broker.log")"
front=$(sed -n 1p "$work/broker")
back=$(sed -n 2p "$work/broker")
"$posetreed" --index "$index" --replica-of "$back" --threads 1 --ready-file "$work/replica" \
  > "$work/replica.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do [ -s "$work/replica" ] && break; sleep 0.1; done
[ -s "$work/replica" ] || fail "the replica did not register: $(cat "$work/replica.log")"
grep -q 'replica: registered with the broker' "$work/replica.log" || fail "no registration logged"
info=$("$posetree" --connect "$front" --attempts 3 --timeout-ms 6000 info) || fail "info: $info"
echo "$info" | grep -q '^build ' || fail "info through the broker: $info"
refused 'attempts' "$posetree" --connect "$front" --attempts 0 info
echo "ok"
