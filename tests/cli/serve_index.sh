# Sourced by the CLI tests that query a daemon: serve_index POSETREED INDEX WORK starts posetreed
# on INDEX at a free loopback port, sets $daemon (its pid, for the caller's EXIT trap) and $ep
# (its endpoint), and fails the test when it does not serve within 10 s.
serve_index() {
  "$1" --index "$2" --bind 'tcp://127.0.0.1:*' --ready-file "$3/endpoint" > "$3/daemon.log" 2>&1 &
  daemon=$!
  for _ in $(seq 100); do [ -s "$3/endpoint" ] && break; sleep 0.1; done
  [ -s "$3/endpoint" ] || fail "posetreed did not start: $(cat "$3/daemon.log")"
  ep=$(cat "$3/endpoint")
}
