#!/usr/bin/env bash
# arm64 build, tests and package, cross-compiled in a Debian 12 chroot so that this machine
# stays clean (docs/INSTALL.md records the last run):
#
#   scripts/cross_arm64.sh [--provision-only] [--no-package]
#
#   1. a minimal bookworm chroot (P2CWS_CROSS_ROOT, default /var/tmp/p2cws-cross-arm64) with
#      arm64 added (dpkg multiarch): crossbuild-essential-arm64, the :arm64 -dev packages of
#      every library the project links, qemu-user-static;
#   2. the project (bind-mounted, read-only except its build-arm64/ and dist/) configured with
#      cmake/aarch64-linux-gnu.cmake: on aarch64 the x86 kernel files are not built, every
#      convolution runs on XNNPACK's NEON kernels (src/nn/CMakeLists.txt);
#   3. under qemu-aarch64-static: `p2cws info`, `p2cws scenarios --dir tests/scenarios`
#      compared with the amd64 binary's output (build/p2cws), and the nn / core / warn / v2x /
#      track unit tests through CTest;
#   4. scripts/package.sh --arch arm64 inside the chroot: dist/p2cws_<version>_arm64.deb.
# Needs root (chroot, mounts) and the Debian mirror; the first run downloads ~1.5 GB.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
root=${P2CWS_CROSS_ROOT:-/var/tmp/p2cws-cross-arm64}
provision_only=0 package=1
for a in "$@"; do
  case "$a" in
    --provision-only) provision_only=1 ;;
    --no-package) package=0 ;;
    -h|--help) sed -n '2,19p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "cross_arm64: unknown option '$a'" >&2; exit 2 ;;
  esac
done
[ "$(id -u)" = 0 ] || { echo "cross_arm64: needs root (chroot)" >&2; exit 2; }
mirror=$(awk '/^URIs:/ {print $2; exit}' /etc/apt/sources.list.d/debian.sources 2> /dev/null ||
         echo http://deb.debian.org/debian)
command -v debootstrap > /dev/null ||
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q debootstrap > /dev/null
if [ ! -x "$root/bin/bash" ]; then
  echo "== debootstrap $root"
  debootstrap --variant=minbase bookworm "$root" "$mirror" > "$root.debootstrap.log" 2>&1 ||
    { tail -20 "$root.debootstrap.log"; exit 1; }
fi
cp /etc/resolv.conf "$root/etc/resolv.conf"
cp /etc/ssl/certs/ca-certificates.crt "$root/etc/ssl/certs/ca-certificates.crt" 2> /dev/null || true
mkdir -p "$root/src" "$root/models" "$root/npm" "$root/shared"
for m in proc sys dev; do mountpoint -q "$root/$m" || mount --bind "/$m" "$root/$m"; done
mountpoint -q "$root/src" || mount --bind "$ROOT" "$root/src"
models=$(readlink -f "$ROOT/models/cache")
mountpoint -q "$root/models" || mount --bind "$models" "$root/models"
# ../shared (evaluation data) where the tests look for it: /src/../shared.
if [ -d "$ROOT/../shared" ]; then
  mountpoint -q "$root/shared" || mount --bind "$(readlink -f "$ROOT/../shared")" "$root/shared"
fi
npm_pkg=${P2CWS_MODEL_PKG_DIR:-${P2CWS_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/p2cws}/npm/human-models-3.0.4}
mountpoint -q "$root/npm" || mount --bind "$npm_pkg" "$root/npm"

# arm64 maintainer scripts (python3:arm64, which libtorch-dev:arm64 pulls in through
# python3-dev) and the built binaries run through qemu-aarch64-static: registered with the
# kernel's binfmt_misc for this script's run (flag F: the interpreter is opened now, from the
# chroot), unregistered at exit. The host's packages are not touched.
binfmt=/proc/sys/fs/binfmt_misc
register_qemu() {
  [ -e "$root/usr/bin/qemu-aarch64-static" ] || return 0
  mountpoint -q "$binfmt" || mount -t binfmt_misc binfmt_misc "$binfmt"
  [ -e "$binfmt/p2cws-aarch64" ] && return 0
  printf '%s' ':p2cws-aarch64:M::\x7fELF\x02\x01\x01\x00\x00\x00\x00\x00\x00\x00\x00\x00\x02\x00\xb7\x00:\xff\xff\xff\xff\xff\xff\xff\x00\xff\xff\xff\xff\xff\xff\xff\xff\xfe\xff\xff\xff:'"$root/usr/bin/qemu-aarch64-static"':F' \
    > "$binfmt/register"
}
cleanup() {
  [ -e "$binfmt/p2cws-aarch64" ] && echo -1 > "$binfmt/p2cws-aarch64"
  for m in shared npm models src dev sys proc; do umount -l "$root/$m" 2> /dev/null || true; done
}
trap cleanup EXIT

in_root() { chroot "$root" /usr/bin/env -i PATH=/usr/sbin:/usr/bin:/sbin:/bin HOME=/root \
  LC_ALL=C.UTF-8 DEBIAN_FRONTEND=noninteractive /bin/bash -euo pipefail -c "$1"; }

echo "== provision (arm64 multiarch)"
if [ ! -e "$root/usr/bin/qemu-aarch64-static" ]; then
  # (an earlier run's half-configured arm64 python may make apt report an error here)
  in_root "apt-get update -q > /dev/null; apt-get install -y -q --no-install-recommends qemu-user-static > /dev/null 2>&1 || true"
  [ -e "$root/usr/bin/qemu-aarch64-static" ] || { echo "cross_arm64: qemu-user-static did not install" >&2; exit 1; }
fi
register_qemu
libs="libopencv-dev libspdlog-dev libyaml-cpp-dev libgtest-dev libgmock-dev libtorch-dev
      libopenblas0-pthread libxnnpack-dev libpthreadpool-dev libmosquitto-dev
      libcpp-httplib-dev libsystemd-dev libsqlite3-dev libpq-dev"
in_root "
dpkg --add-architecture arm64
if [ ! -f /etc/p2cws-cross-chroot ]; then
  apt-get update -q > /dev/null
  dpkg --configure -a > /dev/null 2>&1 || apt-get -f install -y -q > /dev/null 2>&1 || true
  apt-get install -y -q --no-install-recommends crossbuild-essential-arm64 cmake ccache \
    pkg-config dpkg-dev file git qemu-user-static libcli11-dev nlohmann-json3-dev \
    $(for l in $libs; do printf '%s:arm64 ' "$l"; done) > /var/log/p2cws-provision.log 2>&1 ||
    { tail -40 /var/log/p2cws-provision.log; exit 1; }
  echo 'P2CWS arm64 cross chroot (scripts/cross_arm64.sh)' > /etc/p2cws-cross-chroot
fi
# A library added to the project since the chroot was provisioned.
missing=\$(for l in $(echo $libs); do dpkg-query -W -f='\${Status}' \$l:arm64 2> /dev/null | grep -q 'install ok installed' || printf '%s:arm64 ' \$l; done)
if [ -n \"\$missing\" ]; then
  echo \"installing \$missing\"
  apt-get update -q > /dev/null
  apt-get install -y -q --no-install-recommends \$missing > /var/log/p2cws-provision.log 2>&1 ||
    { tail -40 /var/log/p2cws-provision.log; exit 1; }
fi
echo provisioned: \$(dpkg -l | grep -c ':arm64') arm64 packages
"
[ "$provision_only" = 1 ] && exit 0

failed=0
echo "== build (build-arm64/)"
in_root "
cd /src
mkdir -p build-arm64
cmake -S . -B build-arm64 -DCMAKE_TOOLCHAIN_FILE=/src/cmake/aarch64-linux-gnu.cmake \
  -DCMAKE_BUILD_TYPE=Release -DP2CWS_BUILD_TESTS=ON -DP2CWS_BUILD_BENCH=OFF \
  -DP2CWS_ONLY_TESTS='nn;core;warn;v2x;track' -DP2CWS_WITH_TORCH=ON -DP2CWS_FUZZ_SMOKE=OFF \
  -DP2CWS_MODEL_DIR=/models > build-arm64/configure.log 2>&1 ||
  { tail -40 build-arm64/configure.log; exit 1; }
cmake --build build-arm64 -j\$(nproc)
file build-arm64/p2cws
"
echo "== run under qemu-aarch64-static"
in_root "
cd /src
qemu-aarch64-static build-arm64/p2cws info
qemu-aarch64-static build-arm64/p2cws scenarios --dir tests/scenarios --json \
  > /tmp/scen-arm64.json 2> /tmp/scen-arm64.log || { tail -20 /tmp/scen-arm64.log; exit 1; }
cd build-arm64 && ctest --output-on-failure -j\$(nproc) --timeout 1800 > /tmp/ctest-arm64.log 2>&1 || true
tail -25 /tmp/ctest-arm64.log
" || failed=1
grep -q '100% tests passed' "$root/tmp/ctest-arm64.log" || failed=1
if [ -x "$ROOT/build/p2cws" ]; then
  (cd "$ROOT" && build/p2cws scenarios --dir tests/scenarios --json > /tmp/scen-amd64.json)
  if cmp -s /tmp/scen-amd64.json "$root/tmp/scen-arm64.json"; then
    echo "scenarios: arm64's JSON equals amd64's, byte for byte ($(wc -c < /tmp/scen-amd64.json) bytes)"
  else
    echo "scenarios: arm64 and amd64 outputs differ:"
    diff <(tr ',' '\n' < /tmp/scen-amd64.json) <(tr ',' '\n' < "$root/tmp/scen-arm64.json") | head -20
    failed=1
  fi
fi
if [ "$package" = 1 ]; then
  echo "== package"
  in_root "cd /src && P2CWS_MODEL_DIR=/models P2CWS_MODEL_PKG_DIR=/npm P2CWS_PKG_BUILD_DIR=/src/build-arm64-pkg \
    P2CWS_PKG_CMAKE_ARGS='-DCMAKE_TOOLCHAIN_FILE=/src/cmake/aarch64-linux-gnu.cmake' \
    P2CWS_STRIP=aarch64-linux-gnu-strip bash scripts/package.sh --arch arm64"
fi
if [ "$failed" != 0 ]; then
  echo "cross_arm64: a test or the scenario comparison failed (above)" >&2
  exit 1
fi
echo "cross_arm64: all steps passed"
