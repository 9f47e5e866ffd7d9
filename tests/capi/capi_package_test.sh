#!/usr/bin/env bash
# The C API as an engine build uses it: `cmake --install` into a fresh prefix, the example built
# once with pkg-config and once by a separate CMake project (find_package(posetree_c)), both run on
# the tiny index; the library exports posetree_* and nothing else.
# usage: capi_package_test.sh BUILD_DIR SOURCE_DIR INDEX
set -euo pipefail
build=$1 source=$2 index=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$work/prefix" > "$work/install.log" || fail "install: $(tail -5 "$work/install.log")"
libdir=$(cd "$work/prefix" && ls -d lib*/pkgconfig | head -1 | xargs dirname)
for f in include/posetree.h "$libdir/libposetree.so" "$libdir/pkgconfig/posetree.pc" \
         "$libdir/cmake/posetree_c/posetree_cConfig.cmake"; do
  [ -e "$work/prefix/$f" ] || fail "the install has no $f"
done
# Nothing but the C API crosses the library's edge.
others=$(nm -D --defined-only "$work/prefix/$libdir/libposetree.so" | awk '{print $3}' | grep -v '^posetree_' | grep -v '^POSETREE_1$' || true)
[ -z "$others" ] || fail "libposetree.so exports more than posetree_*: $(echo "$others" | head -5)"

example=$source/capi/examples/knn_example.c
export PKG_CONFIG_PATH=$work/prefix/$libdir/pkgconfig
cc -std=c99 -Wall -Wextra -Wpedantic -Werror $(pkg-config --cflags posetree) "$example" \
  -o "$work/example-pc" $(pkg-config --libs posetree) || fail "pkg-config build"
cmake -S "$source/tests/capi/consumer" -B "$work/consumer" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_PREFIX_PATH="$work/prefix" -DEXAMPLE_SOURCE="$example" > "$work/configure.log" 2>&1 \
  || fail "configure: $(tail -20 "$work/configure.log")"
cmake --build "$work/consumer" > "$work/build.log" 2>&1 || fail "build: $(tail -20 "$work/build.log")"

for program in "$work/example-pc" "$work/consumer/consumer"; do
  out=$(LD_LIBRARY_PATH=$work/prefix/$libdir "$program" "$index" 2 40) || fail "$program: $out"
  echo "$out" | grep -q "^match 2:40 .* 0.0000$" || fail "$program's first match: $out"
done
echo "ok: $(echo "$out" | head -1)"
