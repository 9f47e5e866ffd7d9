#!/usr/bin/env bash
# The client library as others use it: `cmake --install` into a fresh prefix, a separate CMake
# project that calls find_package(posetree) and links posetree::client, and that program asking
# a running posetreed (the installed one) over the tiny index.
# usage: client_package_test.sh BUILD_DIR SOURCE_DIR INDEX
set -euo pipefail
build=$1 source=$2 index=$3
work=$(mktemp -d)
daemon=
trap '[ -n "$daemon" ] && kill "$daemon" 2>/dev/null; rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$work/prefix" > "$work/install.log" || fail "install: $(tail -5 "$work/install.log")"
for f in bin/posetreed bin/posetree include/posetree/client/client.h \
         include/posetree/protocol/posetree_generated.h lib/cmake/posetree/posetreeConfig.cmake; do
  [ -e "$work/prefix/$f" ] || fail "the install has no $f"
done
cmake -S "$source/tests/client_consumer" -B "$work/consumer" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$work/prefix" > "$work/configure.log" 2>&1 || fail "configure: $(tail -20 "$work/configure.log")"
cmake --build "$work/consumer" > "$work/build.log" 2>&1 || fail "build: $(tail -20 "$work/build.log")"

"$work/prefix/bin/posetreed" --index "$index" --bind 'tcp://127.0.0.1:*' --ready-file "$work/endpoint" \
  > "$work/daemon.log" 2>&1 &
daemon=$!
for _ in $(seq 100); do [ -s "$work/endpoint" ] && break; sleep 0.1; done
[ -s "$work/endpoint" ] || fail "posetreed did not start: $(cat "$work/daemon.log")"
out=$("$work/consumer/consumer" "$(cat "$work/endpoint")") || fail "consumer: $out"
expected=$("$work/prefix/bin/posetree" --connect "$(cat "$work/endpoint")" info | sed -n 1p)
frames=$(echo "$out" | sed -n 's/^frames \([0-9]*\) .*/\1/p')
[ -n "$frames" ] && echo "$expected" | grep -q " $frames frames" || fail "consumer says '$out', info says '$expected'"
# A frame's own window is its nearest: the first match is clip 0, frame 0.
echo "$out" | grep -q "first match 0:0$" || fail "first match: $out"
# The Python client installed beside them (python/CMakeLists.txt), asking the same daemon.
python=/usr/bin/python3
if "$python" -c "import zmq, flatbuffers, numpy" 2>/dev/null; then
  site=$(ls -d "$work"/prefix/lib/python3*/dist-packages | head -1)
  [ -e "$site/posetree/protocol/KnnRequest.py" ] || fail "the install has no Python package (with its generated protocol) under lib/python3*/dist-packages"
  py=$(PYTHONPATH=$site "$python" -c "import posetree, sys; print(posetree.Client(sys.argv[1], 5000).info()['frame_count'])" "$(cat "$work/endpoint")") || fail "python: $py"
  [ "$py" = "$frames" ] || fail "the installed Python client says $py frames, the consumer $frames"
fi
echo "ok: $out"
