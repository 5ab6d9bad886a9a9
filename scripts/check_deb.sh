#!/usr/bin/env bash
# Installs build/opo_*.deb with apt into a clean Debian 12 root and runs `opo sim --scene
# bedroom` there (the packaging issue's Done-when). Needs root and Debian's package mirror.
# Usage: scripts/check_deb.sh [BUILD_DIR] [ROOT]   (ROOT is made with debootstrap when missing;
# it is reused as it was made, so delete it for a clean run.)
set -euo pipefail
build=${1:-build}
root=${2:-/var/tmp/opo-bookworm-root}
deb=$(ls "$build"/opo_*.deb 2>/dev/null | head -1)
[ -n "$deb" ] || { echo "check_deb: no $build/opo_*.deb (run cpack -G DEB in $build)" >&2; exit 2; }
[ "$(id -u)" -eq 0 ] || { echo "check_deb: needs root (chroot)" >&2; exit 2; }
if [ ! -x "$root/bin/sh" ]; then
  command -v debootstrap > /dev/null || apt-get install -y -q debootstrap
  debootstrap --variant=minbase bookworm "$root" http://deb.debian.org/debian
  cp "$root/var/lib/dpkg/status" "$root/var/lib/dpkg/status.clean"
fi
# Each run starts from the clean package set: packages a previous run pulled in are removed.
if [ -f "$root/var/lib/dpkg/status.clean" ]; then
  chroot "$root" sh -c 'dpkg-query -W -f="\${Package}\n" | sort' > /tmp/check_deb.now
  sed -n 's/^Package: //p' "$root/var/lib/dpkg/status.clean" | sort > /tmp/check_deb.clean
  extra=$(comm -13 /tmp/check_deb.clean /tmp/check_deb.now | tr '\n' ' ')
  [ -z "$extra" ] || chroot "$root" sh -c "DEBIAN_FRONTEND=noninteractive apt-get purge -y -q $extra" > /dev/null
fi
mount -t proc proc "$root/proc"
trap 'umount "$root/proc"' EXIT
cp "$deb" "$root/tmp/"
cp /etc/resolv.conf "$root/etc/resolv.conf"
chroot "$root" sh -c 'apt-get update -q > /dev/null && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends /tmp/'"$(basename "$deb")"' > /tmp/apt.log' \
  || { tail -20 "$root/tmp/apt.log" >&2; exit 1; }
echo "check_deb: $(chroot "$root" dpkg-query -W -f='${Package} ${Version}' opo) installed with $(chroot "$root" sh -c 'dpkg-query -W | wc -l') packages in all"
chroot "$root" sh -c 'cd /tmp && rm -rf bedroom && opo --log-level debug sim --scene bedroom --out bedroom > sim.log 2>&1' || { tail -20 "$root/tmp/sim.log" >&2; exit 1; }
chroot "$root" sh -c 'test -f /tmp/bedroom/report.md && test -f /tmp/bedroom/opo/metrics.json' \
  || { echo "check_deb: opo sim wrote no report.md or opo/metrics.json" >&2; exit 1; }
grep -m1 "data from install: /usr/share/opo" "$root/tmp/sim.log" \
  || { echo "check_deb: the installed opo did not read its data from /usr/share/opo" >&2; exit 1; }
tail -3 "$root/tmp/sim.log"
echo "check_deb: opo sim --scene bedroom ran from the installed package"
