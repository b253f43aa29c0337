#!/usr/bin/env bash
# Installs a built package in a fresh Debian 12 root and uses it as an operator would
# (docs/INSTALL.md records the last run):
#
#   tools/test_package.sh dist/p2cws_<version>_amd64.deb [ROOT]
#
#   1. apt-get install ./p2cws_*.deb: every dependency from Debian's archive;
#   2. p2cws info; p2cws run --input demo --max-frames 50 --out out/x (models found under
#      /usr/share/p2cws with no set-up step): 50 frame lines and a summary;
#   3. the unit as p2cws.service starts it, without systemd: user p2cws, working directory
#      /var/lib/p2cws, `p2cws serve --config /etc/p2cws/service.yaml --run-for 10`: exit 0, frames
#      processed, the dashboard token made 0600 and the conflict record (conflicts.sqlite) in the
#      state folder;
#   4. apt-get purge: nothing left but what policy keeps (the system user).
# ROOT: a debootstrapped folder to reuse (default: a new one, ~3 min). Needs root (chroot) and
# Debian's mirror. Exit 0 when every step passed.
set -euo pipefail
deb=$(readlink -f "${1:?usage: tools/test_package.sh DEB [ROOT]}")
[ -f "$deb" ] || { echo "test_package: $deb not found" >&2; exit 2; }
root=${2:-$(mktemp -d -t p2cws-pkg-XXXX)}
chmod 755 "$root"  # mktemp's 0700 would be the chroot's /, closed to the user p2cws
mirror=$(awk '/^URIs:/ {print $2; exit}' /etc/apt/sources.list.d/debian.sources)
command -v debootstrap > /dev/null ||
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q debootstrap > /dev/null
if [ ! -x "$root/bin/bash" ]; then
  echo "== debootstrap $root"
  debootstrap --variant=minbase bookworm "$root" "$mirror" > "$root.debootstrap.log" 2>&1 ||
    { tail -20 "$root.debootstrap.log"; exit 1; }
  # The archive as this machine sees it (bookworm, -updates, -security), once.
  if [ -f /etc/apt/sources.list.d/debian.sources ]; then
    cp /etc/apt/sources.list.d/debian.sources "$root/etc/apt/sources.list.d/"
    rm -f "$root/etc/apt/sources.list"
  fi
fi
cp /etc/resolv.conf "$root/etc/resolv.conf"
cp /etc/ssl/certs/ca-certificates.crt "$root/etc/ssl/certs/ca-certificates.crt" 2> /dev/null || true
cp "$deb" "$root/tmp/"
for m in proc sys dev; do mountpoint -q "$root/$m" || mount --bind "/$m" "$root/$m"; done
trap 'for m in dev sys proc; do umount -l "$root/$m" 2> /dev/null || true; done' EXIT
name=$(basename "$deb")
start=$(date +%s)
set +e
chroot "$root" /bin/bash -euo pipefail -c "
export DEBIAN_FRONTEND=noninteractive LC_ALL=C.UTF-8
pass() { echo \"PASS: \$*\"; }
echo '== 1. install'
# A reused root: start from no p2cws at all (its dependencies may stay installed).
if dpkg -s p2cws > /dev/null 2>&1; then apt-get purge -y -q p2cws > /dev/null; fi
apt-get update -q > /dev/null
apt-get install -y -q /tmp/$name > /tmp/install.log 2>&1 || { tail -30 /tmp/install.log; exit 1; }
pass \"apt-get install ./$name (\$(grep -c '^Setting up' /tmp/install.log) packages set up)\"
echo '== 2. info and run'
p2cws info | tee /tmp/info.txt
! grep -q missing <(grep 'model dir' /tmp/info.txt) && pass 'p2cws info: models at /usr/share/p2cws'
cd /tmp && rm -rf out
p2cws run --input demo --max-frames 50 --out out/x > /tmp/run.log 2>&1 || { cat /tmp/run.log; exit 1; }
test \"\$(wc -l < out/x/frames.jsonl)\" = 50 && test -s out/x/summary.json
pass \"p2cws run --input demo --max-frames 50: 50 frame lines, summary \$(grep -o '\"frames\": *[0-9]*' out/x/summary.json | head -1), \$(grep -o '\"confirmed_tracks\": *[0-9]*' out/x/summary.json)\"
echo '== 3. the unit, as p2cws.service starts it'
getent passwd p2cws > /dev/null && pass 'system user p2cws exists'
cd /var/lib/p2cws
runuser -u p2cws -- /usr/bin/p2cws serve --config /etc/p2cws/service.yaml --run-for 10 \
  > /tmp/serve.log 2>&1 || { tail -30 /tmp/serve.log; exit 1; }
n=\$(grep -o '\"frames\": *[0-9]*' /tmp/serve.log | head -1 | grep -o '[0-9]*\$')
test \"\${n:-0}\" -ge 20 || { echo \"serve processed \${n:-no} frames in 10 s\"; tail -30 /tmp/serve.log; exit 1; }
pass \"serve --run-for 10 as p2cws: exit 0, \$n frames processed (the demo paced at 10 fps, after model loading)\"
test \"\$(stat -c '%a %U' /var/lib/p2cws/dashboard.token)\" = '600 p2cws' &&
  pass 'dashboard token /var/lib/p2cws/dashboard.token: 0600, owned by p2cws'
test \"\$(stat -c '%U' /var/lib/p2cws/conflicts.sqlite)\" = p2cws &&
  test \"\$(head -c 15 /var/lib/p2cws/conflicts.sqlite)\" = 'SQLite format 3' &&
  pass \"conflict record /var/lib/p2cws/conflicts.sqlite: an SQLite file owned by p2cws (\$(stat -c %s /var/lib/p2cws/conflicts.sqlite) bytes)\"
echo '== 4. purge'
apt-get purge -y -q p2cws > /tmp/purge.log 2>&1 || { tail -20 /tmp/purge.log; exit 1; }
left=\$(ls -d /etc/p2cws /var/lib/p2cws /usr/share/p2cws /usr/share/doc/p2cws /usr/bin/p2cws \
        /lib/systemd/system/p2cws.service 2> /dev/null || true)
test -z \"\$left\" || { echo \"left after purge: \$left\"; exit 1; }
pass 'purge: no file of the package left (the system user p2cws stays, as Debian policy keeps it)'
"
rc=$?
set -e
echo "test_package: exit $rc after $(($(date +%s) - start)) s (root: $root)"
exit $rc
