#!/usr/bin/env bash
# ctest's web/viewer: the browser test under node, or a skip (77) with the reason.
set -euo pipefail
if ! command -v node >/dev/null; then
  echo "SKIP: no node (.ci/install-deps.sh installs nodejs)"
  exit 77
fi
exec node "$(dirname "$0")/viewer_browser_test.mjs"
