#!/usr/bin/env bash
# Real data for the tests: the head CT of Debian's invesalius-examples, unpacked (not installed)
# into build/data. Idempotent; needs only the Debian archive.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
data="$root/build/data"
target="$data/invesalius/Cranium"
if [ -f "$target/main.plist" ]; then
  echo "voxx test data: present in $target"
  exit 0
fi
mkdir -p "$data/download"
cd "$data/download"
if ! ls invesalius-examples_*.deb >/dev/null 2>&1; then
  apt-get download invesalius-examples || {
    [ "$(id -u)" -eq 0 ] && apt-get update -q && apt-get download invesalius-examples
  }
fi
rm -rf x && dpkg -x invesalius-examples_*.deb x
mkdir -p "$target"
tmp="$(mktemp -d "$data/inv.XXXXXX")"
tar xzf x/usr/share/doc/invesalius-examples/examples/Cranium.inv3 -C "$tmp"
# The archive holds one folder with a random name: move its contents into place.
mv "$tmp"/*/* "$target"/
rm -rf "$tmp" x
echo "voxx test data: unpacked into $target"
