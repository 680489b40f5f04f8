#!/usr/bin/env bash
# Downloads pinned Debian packages with apt-get, checks each one's sha256 against the table below
# and unpacks it with dpkg -x into DIR/x, for the real-data fetch scripts (the bounds of the
# real-data CTests were measured on these versions and bytes). Three attempts, for a mirror that
# drops a connection. DIR is private to the caller (mode 700): as root, apt-get then downloads
# unsandboxed, which it says in one warning, rather than into a folder anyone may write to.
# Usage: tests/realdata/unpack_debs.sh DIR PACKAGE=VERSION...
set -euo pipefail
# The bytes the figures were measured on (SHA256 of Debian 12's packages, from apt-cache show).
declare -A sha256=(
  [dreamchess-data=0.3.0-2]=c19908bd43e6a27953cdb17933a3c41d825497101d9117081621e2cc6732f521
  [brutalchess=0.5.2+dfsg-8]=6a8eb05fa361edbe389729cfc09d3b0338df3015b39e6b0371dfd926cad16fe5
  [povray-examples=1:3.7.0.10-2]=fc77f31ee874a3360281e0843665834549b8a1246462dbdff460ca23d93f3558
  [povray-includes=1:3.7.0.10-2]=ed86f6347906f833962653a2783d26fc1bde11ee5dd9a13d0e280d47ee8be96a
  [libcgal-demo=5.5.1-2]=78b09b23d4d6d1bf15552a1060b419ab3fc09918486462faed197e5fc6ac3735
)
dir=${1:?usage: unpack_debs.sh DIR PACKAGE=VERSION...}
shift
for pin in "$@"; do
  [ -n "${sha256[$pin]:-}" ] || { echo "unpack_debs: $pin has no pinned sha256 (add it to the table)" >&2; exit 1; }
done
mkdir -p "$dir"
chmod 700 "$dir"
for attempt in 1 2 3; do
  (cd "$dir" && apt-get download "$@" >/dev/null 2>"$dir/apt.log") && break
  [ "$attempt" = 3 ] && { echo "unpack_debs: apt-get download $* failed 3 times:" >&2; cat "$dir/apt.log" >&2; exit 1; }
  sleep 5
done
for d in "$dir"/*.deb; do
  pin="$(dpkg-deb -f "$d" Package)=$(dpkg-deb -f "$d" Version)"
  actual=$(sha256sum "$d" | cut -d' ' -f1)
  if [ "$actual" != "${sha256[$pin]:-}" ]; then
    echo "unpack_debs: $(basename "$d") ($pin) has sha256 $actual, not the pinned ${sha256[$pin]:-(none)}" >&2
    exit 1
  fi
  dpkg -x "$d" "$dir/x"
done
