#!/usr/bin/env bash
# Check the systemd files offline (no systemd as PID 1 needed):
#  1. `systemd-analyze verify` on each unit (ssm.service, ssm-record.service); any warning fails, since verify
#     exits 0 on unknown keys and bad values and only prints them;
#  2. `systemd-analyze security --offline=yes`: fail if the exposure is above
#     SSM_MAX_EXPOSURE (default 1.5; 0 = locked down, 10 = unprotected);
#  3. the sysusers and tmpfiles files, applied to an empty scratch root.
# Installs systemd-analyze with apt-get if it is missing (CI: `.ci/run`).
#
# verify checks that every Exec*= binary exists. On a clean clone there is no
# /usr/local/bin/ssmd, and building the daemon just for this would cost minutes,
# so verify runs on a temporary copy of the unit with ExecStart's program
# replaced by /bin/true (same arguments, same name ssm.service, every other
# line unchanged). User=ssm needs no such trick: verify does not resolve users.
set -euo pipefail
cd "$(dirname "$0")/.."
max_exposure=${SSM_MAX_EXPOSURE:-1.5}

as_root() {
    if [ "$(id -u)" -eq 0 ]; then
        "$@"
    elif command -v sudo >/dev/null 2>&1; then
        sudo -n "$@"
    else
        echo "not root and no sudo: cannot run $*" >&2
        return 1
    fi
}

if ! command -v systemd-analyze >/dev/null 2>&1; then
    if ! command -v apt-get >/dev/null 2>&1; then
        echo "error: systemd-analyze is missing and there is no apt-get to install it;" \
            "install systemd (>= 252) by hand" >&2
        exit 1
    fi
    echo "systemd-analyze not found: installing the systemd package with apt-get"
    if ! as_root env DEBIAN_FRONTEND=noninteractive apt-get update -qq ||
        ! as_root env DEBIAN_FRONTEND=noninteractive \
            apt-get install -y -qq --no-install-recommends systemd >/dev/null; then
        echo "error: could not install systemd with apt-get (needs root or" \
            "password-less sudo)" >&2
        exit 1
    fi
    command -v systemd-analyze >/dev/null 2>&1 || {
        echo "error: systemd installed but systemd-analyze still not on PATH" >&2
        exit 1
    }
fi
systemd-analyze --version | head -n 1

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

check_unit() {
    local unit=$1 name line exposure
    echo "-- verify $unit (ExecStart program -> /bin/true in a temporary copy)"
    grep -q '^ExecStart=/usr/local/bin/ssmd ' "$unit" || {
        echo "error: $unit: expected 'ExecStart=/usr/local/bin/ssmd ...' (the runtime's binary)" >&2
        exit 1
    }
    name=$(basename "$unit")
    sed 's|^ExecStart=/usr/local/bin/ssmd |ExecStart=/bin/true |' "$unit" >"$tmp/$name"
    if ! systemd-analyze verify --man=no "$tmp/$name" >"$tmp/verify.log" 2>&1; then
        cat "$tmp/verify.log" >&2
        echo "error: systemd-analyze verify failed" >&2
        exit 1
    fi
    if [ -s "$tmp/verify.log" ]; then
        sed "s|$tmp/|$(dirname "$unit")/|" "$tmp/verify.log" >&2
        echo "error: systemd-analyze verify printed warnings (above)" >&2
        exit 1
    fi
    echo "ok"

    echo "-- security --offline=yes $unit (fail above $max_exposure)"
    systemd-analyze security --offline=yes "$unit" >"$tmp/security.log" 2>&1 || {
        cat "$tmp/security.log" >&2
        echo "error: systemd-analyze security failed" >&2
        exit 1
    }
    grep '✗' "$tmp/security.log" || true
    line=$(grep 'Overall exposure level' "$tmp/security.log" || true)
    exposure=$(printf '%s\n' "$line" | sed -n 's/.*: \([0-9][0-9.]*\).*/\1/p')
    if [ -z "$exposure" ]; then
        cat "$tmp/security.log" >&2
        echo "error: no exposure level in the output above" >&2
        exit 1
    fi
    echo "$line"
    if awk -v e="$exposure" -v m="$max_exposure" 'BEGIN { exit !(e > m) }'; then
        echo "error: exposure $exposure > $max_exposure" >&2
        exit 1
    fi
    echo "ok: exposure $exposure <= $max_exposure"
}

for unit in systemd/ssm.service systemd/ssm-record.service; do
    check_unit "$unit"
done

echo "-- sysusers and tmpfiles on a scratch root"
if command -v systemd-sysusers >/dev/null 2>&1; then
    mkdir -p "$tmp/root/etc" "$tmp/root/tmp"
    systemd-sysusers --root="$tmp/root" "$PWD/systemd/ssm.sysusers.conf"
    grep -q '^ssm:' "$tmp/root/etc/passwd" && grep -q '^ssm:' "$tmp/root/etc/group" || {
        echo "error: systemd-sysusers did not create user and group ssm" >&2
        exit 1
    }
    # Creating /tmp/iceoryx2 owned by ssm needs chown, i.e. root.
    if [ "$(id -u)" -eq 0 ] && command -v systemd-tmpfiles >/dev/null 2>&1; then
        systemd-tmpfiles --root="$tmp/root" --create "$PWD/systemd/ssm.tmpfiles.conf"
        uid=$(awk -F: '$1 == "ssm" { print $3 }' "$tmp/root/etc/passwd")
        got=$(stat -c '%a %u' "$tmp/root/tmp/iceoryx2" 2>/dev/null || true)
        [ "$got" = "750 $uid" ] || {
            echo "error: /tmp/iceoryx2 is '$got', expected mode 750 owned by ssm ($uid)" >&2
            exit 1
        }
        echo "ok"
    else
        echo "ok (sysusers; tmpfiles skipped: needs root)"
    fi
else
    echo "skipped: no systemd-sysusers"
fi
