#!/usr/bin/env bash
# Downloads pinned Debian packages with apt-get and unpacks them with dpkg -x into DIR/x, for the
# real-data fetch scripts (the bounds of the real-data CTests were measured on these versions).
# Three attempts, for a mirror that drops a connection.
# Usage: tests/realdata/unpack_debs.sh DIR PACKAGE=VERSION...
set -euo pipefail
dir=${1:?usage: unpack_debs.sh DIR PACKAGE=VERSION...}
shift
mkdir -p "$dir"
chmod 777 "$dir"  # apt-get download runs as _apt where it can
for attempt in 1 2 3; do
  (cd "$dir" && apt-get download "$@" >/dev/null) && break
  [ "$attempt" = 3 ] && { echo "unpack_debs: apt-get download $* failed 3 times" >&2; exit 1; }
  sleep 5
done
for d in "$dir"/*.deb; do dpkg -x "$d" "$dir/x"; done
