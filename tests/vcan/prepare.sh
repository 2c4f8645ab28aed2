#!/bin/bash
# Installs what the vcan test (CTest label `vcan`) needs and caches Debian's generic kernel outside
# the build tree. Idempotent and quick once cached; .ci/run calls it before ctest:
#   bash tests/vcan/prepare.sh
# Needs root for apt-get. Environment: RIGMPC_VCAN_CACHE (default /var/cache/rigmpc/vcan).
# The kernel: the image that linux-image-amd64 depends on (bookworm: 6.1, the generic flavour; the
# -cloud- flavour has no CAN). Its modules are uncompressed .ko files; busybox depmod indexes them in
# the guest.
set -euo pipefail

cache="${RIGMPC_VCAN_CACHE:-/var/cache/rigmpc/vcan}"
mkdir -p "$cache"

need=()
command -v qemu-system-x86_64 >/dev/null || need+=(qemu-system-x86)
[ -x /bin/busybox ] && /bin/busybox --list 2>/dev/null | grep -qx depmod || need+=(busybox-static)
command -v cpio >/dev/null || need+=(cpio)
updated=0
apt_update() {
  if [ "$updated" = 0 ]; then
    apt-get update -qq
    updated=1
  fi
}
if [ "${#need[@]}" -gt 0 ]; then
  echo "vcan prepare: installing ${need[*]}"
  apt_update
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi

if [ ! -s "$cache/kernel/vmlinuz" ]; then
  pkg=$(apt-cache depends linux-image-amd64 2>/dev/null | sed -n 's/^ *Depends: \(linux-image-[0-9.]*-[0-9]*-amd64\)$/\1/p' | head -1)
  if [ -z "$pkg" ]; then
    apt_update
    pkg=$(apt-cache depends linux-image-amd64 | sed -n 's/^ *Depends: \(linux-image-[0-9.]*-[0-9]*-amd64\)$/\1/p' | head -1)
  fi
  [ -n "$pkg" ] || { echo "vcan prepare: cannot find the kernel package of linux-image-amd64" >&2; exit 1; }
  case "$pkg" in *cloud*) echo "vcan prepare: $pkg is a cloud kernel without CAN" >&2; exit 1 ;; esac
  echo "vcan prepare: downloading $pkg"
  work=$(mktemp -d "$cache/dl.XXXXXX")
  (cd "$work" && apt-get download -qq "$pkg" 2>/dev/null) || { apt_update; (cd "$work" && apt-get download -qq "$pkg"); }
  rm -rf "$work/x"
  dpkg-deb -x "$work"/"$pkg"_*.deb "$work/x"
  kver=$(ls "$work/x/lib/modules" | head -1)
  rm -rf "$cache/kernel.new"
  mkdir -p "$cache/kernel.new/modules"
  cp "$work/x/boot/vmlinuz-$kver" "$cache/kernel.new/vmlinuz"
  # Only the CAN modules go into the initramfs; keep them (and their paths) in the cache.
  (cd "$work/x/lib/modules/$kver" && find kernel/net/can kernel/drivers/net/can -name '*.ko' | \
     while read -r m; do mkdir -p "$cache/kernel.new/modules/$(dirname "$m")"; cp "$m" "$cache/kernel.new/modules/$m"; done)
  cp "$work/x/lib/modules/$kver/modules.builtin" "$cache/kernel.new/modules/" 2>/dev/null || true
  cp "$work/x/lib/modules/$kver/modules.order" "$cache/kernel.new/modules/" 2>/dev/null || true
  echo "$kver" > "$cache/kernel.new/version"
  rm -rf "$cache/kernel" "$work"
  mv "$cache/kernel.new" "$cache/kernel"
fi
echo "vcan prepare: kernel $(cat "$cache/kernel/version") in $cache/kernel; qemu $(qemu-system-x86_64 --version | head -1)"
