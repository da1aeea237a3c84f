#!/bin/sh
# browser_check.sh CHROMIUM THREE_JS_DIR CMAKE -D... -P browser_check.cmake
#
# Runs browser_check.cmake (a producer writes animation.html, headless Chromium runs its #selftest),
# or exits with 77, which CTest reports as skipped (SKIP_RETURN_CODE), never as passed, when the
# browser or three.js is missing: the page cannot be tested without them.
chromium=$1
three=$2
cmake=$3
shift 3
if ! command -v "$chromium" >/dev/null 2>&1; then
  echo "browser_check: SKIPPED: no browser '$chromium' (install Debian's chromium, or set the CMake cache variable MBKIN_CHROMIUM)"
  exit 77
fi
if [ ! -f "$three/three.min.js" ]; then
  echo "browser_check: SKIPPED: three.js not found in $three (install Debian's libjs-three)"
  exit 77
fi
exec "$cmake" "-DCHROMIUM=$chromium" "$@"
