#!/usr/bin/env bash
# check_isa_object.sh NM READELF OBJECT ENTRY...: fails unless OBJECT (one instruction set's
# encoder kernels) defines no global symbol but the ENTRYs, has no COMDAT group left, and
# refers to no Eigen symbol of another object. See cmake/PosetreeIsaLibrary.cmake.
set -euo pipefail
nm=$1
readelf=$2
object=$3
shift 3
defined=$("$nm" -g --defined-only "$object" | awk '{print $3}' | LC_ALL=C sort)
expected=$(printf '%s\n' "$@" | LC_ALL=C sort)
if [ "$defined" != "$expected" ]; then
  echo "$object: global symbols other than the entry points ($*):" >&2
  comm -23 <(echo "$defined") <(echo "$expected") | head -20 >&2
  exit 1
fi
if "$readelf" -gW "$object" | grep -q 'COMDAT group'; then
  echo "$object: still has COMDAT groups, which the linker could merge with other objects'" >&2
  exit 1
fi
if "$nm" -u -C "$object" | grep -q 'Eigen'; then
  echo "$object: refers to Eigen symbols defined elsewhere:" >&2
  "$nm" -u -C "$object" | grep 'Eigen' | head -20 >&2
  exit 1
fi
echo "$object: only $* are global; no COMDAT groups, no outside Eigen symbols"
