#!/usr/bin/env bash
# The viewer on an index: posetreed on a free loopback port, posetree-web on 127.0.0.1:PORT, the
# page opened in a browser where one is found; Ctrl-C stops both.
#   open_viewer.sh POSETREED POSETREE_WEB STATIC_DIR INDEX [PORT]
set -euo pipefail
posetreed=$1 gateway=$2 static=$3 index=$4 port=${5:-8730}
work=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null; wait; rm -rf "$work"' EXIT
"$posetreed" --index "$index" --bind 'tcp://127.0.0.1:*' --ready-file "$work/endpoint" --log-level warn &
for _ in $(seq 200); do [ -s "$work/endpoint" ] && break; sleep 0.05; done
[ -s "$work/endpoint" ] || { echo "posetreed did not start on $index" >&2; exit 1; }
"$gateway" --connect "$(cat "$work/endpoint")" --listen "127.0.0.1:$port" --static "$static" \
  --ready-file "$work/url" &
for _ in $(seq 200); do [ -s "$work/url" ] && break; sleep 0.05; done
[ -s "$work/url" ] || { echo "posetree-web did not start on port $port" >&2; exit 1; }
url=$(cat "$work/url")
echo "viewer: $url (Ctrl-C stops it)"
for open in xdg-open chromium firefox; do
  if command -v "$open" >/dev/null && [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ]; then
    "$open" "$url" >/dev/null 2>&1 &
    break
  fi
done
wait
