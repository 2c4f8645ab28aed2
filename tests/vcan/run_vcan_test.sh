#!/bin/bash
# The vcan test (CTest `vcan`, label vcan): boots Debian's generic kernel under qemu-system-x86_64
# (software emulation) with an initramfs of busybox-static, the CAN modules and the static test
# binary, creates vcan0 and runs the controller's plant against the emulator's rig node over it.
# The guest prints "RIGMPC-VCAN: PASS" or "RIGMPC-VCAN: FAIL" on the serial console, which this
# script reads. Exit 0 pass, 1 fail, 77 skipped (CTest SKIP_RETURN_CODE) with the reason.
# With RIGMPC and CONFIG_DIR it also runs the commissioning chain (guest/commissioning.sh: check,
# identify --write and run, each a rigmpc process, over vcan0) with the dynamically linked rigmpc and
# the shared libraries it needs copied into the initramfs.
#   run_vcan_test.sh SELFTEST_BINARY [RIGMPC CONFIG_DIR]        (or --not-built)
# Environment: RIGMPC_VCAN_CACHE (default /var/cache/rigmpc/vcan, filled by prepare.sh),
# RIGMPC_QEMU_ACCEL (default tcg), RIGMPC_VCAN_TIMEOUT (seconds, default 240).
set -uo pipefail

skip() { echo "SKIPPED: vcan test: $*"; exit 77; }
here=$(cd "$(dirname "$0")" && pwd)
if [ "${1:-}" = "--not-built" ] || [ -z "${1:-}" ]; then
  skip "the static test binary is not built (a sanitizer or fuzzer build, or no libyaml-cpp.a; -DRIGMPC_STATIC_TESTS=ON insists)"
fi
selftest=$1
rigmpc=${2:-}
config_dir=${3:-}
[ -x "$selftest" ] || skip "no test binary at $selftest"
if [ -n "$rigmpc" ]; then
  [ -x "$rigmpc" ] || { echo "FAIL: no rigmpc at $rigmpc"; exit 1; }
  [ -f "$config_dir/rig.yaml" ] || { echo "FAIL: no rig.yaml in $config_dir"; exit 1; }
fi
cache="${RIGMPC_VCAN_CACHE:-/var/cache/rigmpc/vcan}"
command -v qemu-system-x86_64 >/dev/null || skip "qemu-system-x86_64 is not installed (run: bash $here/prepare.sh)"
[ -x /bin/busybox ] || skip "busybox-static is not installed (run: bash $here/prepare.sh)"
/bin/busybox --list | grep -qx depmod || skip "/bin/busybox has no depmod: install busybox-static (run: bash $here/prepare.sh)"
command -v cpio >/dev/null || skip "cpio is not installed (run: bash $here/prepare.sh)"
[ -s "$cache/kernel/vmlinuz" ] || skip "no cached kernel in $cache/kernel (run: bash $here/prepare.sh)"
if file "$selftest" 2>/dev/null | grep -q 'dynamically linked'; then
  echo "FAIL: $selftest is dynamically linked; the initramfs needs a static binary"; exit 1
fi

kver=$(cat "$cache/kernel/version")
work=$(mktemp -d "${TMPDIR:-/tmp}/rigmpc-vcan.XXXXXX")
trap 'rm -rf "$work"' EXIT
root="$work/root"
mkdir -p "$root"/{bin,sbin,proc,sys,dev,tmp,etc,lib/modules/"$kver"}
cp /bin/busybox "$root/bin/busybox"
for applet in sh mount modprobe depmod insmod ip echo cat poweroff sleep dmesg uname ls mkdir awk grep sed \
              tail wc tr; do
  ln -s busybox "$root/bin/$applet"
done
for m in kernel/drivers/net/can/dev/can-dev.ko kernel/drivers/net/can/vcan.ko kernel/net/can/can.ko \
         kernel/net/can/can-raw.ko; do
  [ -f "$cache/kernel/modules/$m" ] || { echo "FAIL: $m missing from the cached kernel"; exit 1; }
  mkdir -p "$root/lib/modules/$kver/$(dirname "$m")"
  cp "$cache/kernel/modules/$m" "$root/lib/modules/$kver/$m"
done
cp "$cache/kernel/modules/modules.builtin" "$root/lib/modules/$kver/" 2>/dev/null || true
cp "$selftest" "$root/bin/vcan_selftest"
if [ -n "$rigmpc" ]; then
  # The binary, every shared library ldd names (at the same path) and the dynamic loader.
  cp "$rigmpc" "$root/bin/rigmpc"
  for lib in $(ldd "$rigmpc" | awk '$2 == "=>" && $3 ~ /^\// {print $3} $1 ~ /^\// {print $1}'); do
    mkdir -p "$root$(dirname "$lib")"
    cp -L "$lib" "$root$lib"
  done
  mkdir -p "$root/share"
  cp -r "$config_dir" "$root/share/rigmpc"
  cp "$here/guest/commissioning.sh" "$root/bin/commissioning.sh"
  chmod +x "$root/bin/commissioning.sh"
fi
cat > "$root/init" <<'INIT'
#!/bin/sh
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
echo "RIGMPC-VCAN: guest up, kernel $(uname -r)"
depmod
ok=1
for m in can-dev can can-raw vcan; do
  modprobe $m || { echo "RIGMPC-VCAN: modprobe $m failed"; ok=0; }
done
if [ $ok = 1 ] && ip link add dev vcan0 type vcan && ip link set up vcan0; then
  /bin/vcan_selftest vcan0
  rc=$?
  if [ -x /bin/commissioning.sh ]; then
    PATH=/bin /bin/commissioning.sh can:vcan0 can:vcan0 /share/rigmpc || rc=1
  fi
else
  echo "RIGMPC-VCAN: cannot set up vcan0"
  rc=1
fi
if [ $rc = 0 ]; then echo "RIGMPC-VCAN: PASS"; else echo "RIGMPC-VCAN: FAIL (exit $rc)"; fi
poweroff -f
INIT
chmod +x "$root/init"
(cd "$root" && find . | cpio -o -H newc --quiet | gzip -1) > "$work/initrd.gz"

accel="${RIGMPC_QEMU_ACCEL:-tcg}"
limit="${RIGMPC_VCAN_TIMEOUT:-240}"
log="$work/console.log"
start=$(date +%s%N)
timeout "$limit" qemu-system-x86_64 -accel "$accel" -m 512 -smp 2 -nographic -no-reboot \
  -kernel "$cache/kernel/vmlinuz" -initrd "$work/initrd.gz" \
  -append "console=ttyS0 panic=-1 quiet loglevel=3" -nic none > "$log" 2>&1 < /dev/null
qrc=$?
end=$(date +%s%N)
tr -d '\r' < "$log" | grep -v '^$' | sed 's/^/  guest| /'
ms=$(( (end - start) / 1000000 ))
printf 'vcan test: qemu (%s) ran %d.%03d s\n' "$accel" $((ms / 1000)) $((ms % 1000))
if grep -q 'RIGMPC-VCAN: PASS' "$log"; then echo "vcan test: PASS"; exit 0; fi
[ $qrc = 124 ] && echo "vcan test: qemu timed out after $limit s"
echo "vcan test: FAIL"
exit 1
