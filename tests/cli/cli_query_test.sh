#!/usr/bin/env bash
# posetree's global options (--connect, --json, --timeout-ms) before or after the command give the
# same answer; --help lists examples. Runs posetreed on the tiny index.
# usage: cli_query_test.sh POSETREED POSETREE INDEX
set -euo pipefail
posetreed=$1 posetree=$2 index=$3
work=$(mktemp -d)
daemon=
trap '[ -n "$daemon" ] && kill "$daemon" 2>/dev/null; rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

"$posetree" --help > "$work/help" || fail "--help exited $?"
grep -q '^Examples' "$work/help" || fail "--help lists no examples: $(cat "$work/help")"
grep -q 'posetree knn --clip 01_01 --frame 40 -k 5 --json' "$work/help" || fail "--help lacks the knn example"

source "$(dirname "$0")/serve_index.sh"
serve_index "$posetreed" "$index" "$work"

before=$("$posetree" --connect "$ep" --json --timeout-ms 5000 knn --clip 2 --frame 40 -k 5) || fail "options before: $before"
after=$("$posetree" knn --clip 2 --frame 40 -k 5 --json --connect "$ep" --timeout-ms 5000) || fail "options after: $after"
mixed=$("$posetree" --connect "$ep" knn --json --clip 2 --frame 40 -k 5) || fail "options mixed: $mixed"
[ "$before" = "$after" ] || fail "before and after differ: $before vs $after"
[ "$before" = "$mixed" ] || fail "before and mixed differ"
echo "$before" | grep -q '"matches"' || fail "not JSON: $before"
info=$("$posetree" info --connect "$ep" --json) || fail "info"
echo "$info" | grep -q '"exemplars"' || fail "info --json after the command: $info"
# An option neither the command nor the app knows is still refused.
if "$posetree" info --connect "$ep" --no-such-option > "$work/out" 2>&1; then fail "--no-such-option accepted"; fi
echo "ok"
