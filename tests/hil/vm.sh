#!/bin/bash
# Hardware-in-the-loop VM: boots Debian's linux-image-6.1.*-amd64 kernel under
# qemu-system-x86_64 (TCG, no KVM needed) with a busybox initramfs that loads
# can, can-raw, can-dev, vcan and virtio_console, creates vcan0, runs a payload
# script and powers off. The payload's output and exit code come back on the
# serial console between markers, the files it sends with `hil-block NAME
# FILE` on a virtio serial port (printed after the console's output).
#
#   tests/hil/vm.sh prepare
#       Fills the cache (default build/hil/, override with HIL_CACHE): downloads
#       the kernel package with apt-get download, keeps vmlinuz and the CAN
#       modules, builds the base initramfs. `run` does this when needed.
#   tests/hil/vm.sh run --payload SCRIPT [--bin FILE ...] [--file SRC[:DEST] ...]
#                       [--timeout S] [--mem MB] [--smp N] [--console FILE] [--verbose]
#       SCRIPT runs under busybox sh in /hil with PATH starting /hil/bin. Each
#       --bin FILE is copied to /hil/bin/ with every shared library ldd lists
#       (and the dynamic loader) at the same path; --file copies a file or a
#       directory to DEST (default /hil/<name>). Prints the payload's output
#       and exits with its exit code. --console saves the whole serial log
#       (also kept as $HIL_CACHE/last-console.log); --verbose streams it.
#
# Exit codes of the harness itself (never a silent skip):
#   125  setup failure (kernel package not resolvable or downloadable, missing
#        tool, module missing, ldd "not found", vcan0 could not be created)
#   124  timeout: the VM did not boot, or the payload did not end, in S seconds
#   otherwise the payload's exit code.
#
# Environment: HIL_CACHE (cache dir), HIL_KERNEL_PKG (exact kernel package,
# e.g. linux-image-6.1.0-58-amd64), HIL_QEMU (qemu binary), HIL_KERNEL_IMAGE
# (vmlinux, the default: the ELF extracted from vmlinuz and booted through
# PVH, about 5 s faster under TCG; or vmlinuz, the bzImage as shipped).
set -euo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ROOT="$(cd "$HERE/../.." && pwd)"
CACHE="${HIL_CACHE:-$ROOT/build/hil}"
QEMU="${HIL_QEMU:-qemu-system-x86_64}"
PY="${PY:-/usr/bin/python3}"
[ -x "$PY" ] || PY=python3
# virtio_pci + virtio_console: the data port (hil-block), far faster under
# TCG than the 16550 console for the logs that come back.
MODULES=(can can-raw can-dev vcan virtio_pci virtio_console)
BASE_VERSION=4   # bump when the base initramfs layout or /init changes

die() { echo "vm.sh: ERROR: $*" >&2; exit 125; }
note() { echo "vm.sh: $*" >&2; }
now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }'; }

need_tool() {
    local t
    for t in "$@"; do
        command -v "$t" >/dev/null 2>&1 || die "'$t' not found (Debian packages: qemu-system-x86 busybox-static xz-utils iproute2)"
    done
}

# ---------------------------------------------------------------- kernel ----
resolve_kernel_pkg() {
    if [ -n "${HIL_KERNEL_PKG:-}" ]; then echo "$HIL_KERNEL_PKG"; return; fi
    local pkg
    pkg="$(apt-cache depends linux-image-amd64 2>/dev/null \
           | sed -n 's/^ *Depends: \(linux-image-6\.1\.[0-9.]*-[0-9]*-amd64\)$/\1/p' | head -n1)" || true
    if [ -z "$pkg" ]; then
        pkg="$(apt-cache pkgnames linux-image-6.1 2>/dev/null \
               | grep -E '^linux-image-6\.1\.[0-9.]+-[0-9]+-amd64$' | sort -V | tail -n1)" || true
    fi
    echo "$pkg"
}

# Module name -> file, for the extracted tree; names normalised to '_'.
declare -A MODPATH=()
declare -a MODORDER=()
declare -A MODSEEN=()
index_modules() {
    local f n
    while IFS= read -r f; do
        n="$(basename "$f")"; n="${n%%.ko*}"; n="${n//-/_}"
        MODPATH[$n]="$f"
    done < <(find "$1" -name '*.ko' -o -name '*.ko.xz' -o -name '*.ko.zst' -o -name '*.ko.gz')
}
modinfo_depends() {   # prints the depends= list of a module file, one per line
    local f="$1"
    case "$f" in
        *.xz)  xz -dc "$f" ;;
        *.zst) zstd -dc "$f" ;;
        *.gz)  gzip -dc "$f" ;;
        *)     cat "$f" ;;
    esac | tr '\0' '\n' | sed -n 's/^depends=//p' | head -n1 | tr ',' '\n' | sed '/^$/d'
}
add_module() {   # depth first: dependencies before the module
    local n="${1//-/_}" d
    [ -n "${MODSEEN[$n]:-}" ] && return 0
    MODSEEN[$n]=1
    [ -n "${MODPATH[$n]:-}" ] || die "kernel module '$n' not found in the kernel package"
    for d in $(modinfo_depends "${MODPATH[$n]}"); do add_module "$d"; done
    MODORDER+=("$n")
}

# The bzImage decompresses itself in about 5 s under TCG; booting the plain ELF
# vmlinux through its PVH entry point (CONFIG_PVH=y) skips that. Extracted
# like the kernel's scripts/extract-vmlinux: from the compressed payload's magic.
extract_vmlinux() {
    local kdir="$1" z="$1/vmlinuz" off magic tool
    [ -f "$kdir/vmlinux" ] || [ -f "$kdir/vmlinux.none" ] && return 0
    for magic in xz gzip zstd; do
        case $magic in
            xz)   off="$(grep -abo $'\xfd7zXZ\x00' "$z" | head -n1 | cut -d: -f1 || true)"; tool="xz -dc --single-stream" ;;
            gzip) off="$(LC_ALL=C grep -abo $'\x1f\x8b\x08' "$z" | head -n1 | cut -d: -f1 || true)"; tool="gzip -dc" ;;
            zstd) off="$(LC_ALL=C grep -abo $'\x28\xb5\x2f\xfd' "$z" | head -n1 | cut -d: -f1 || true)"; tool="zstd -dc" ;;
        esac
        [ -n "$off" ] || continue
        command -v "${tool%% *}" >/dev/null 2>&1 || continue
        tail -c +"$((off + 1))" "$z" | $tool > "$kdir/vmlinux.tmp" 2>/dev/null || true
        if [ "$(head -c 4 "$kdir/vmlinux.tmp" 2>/dev/null | od -An -c | tr -d ' ')" = '177ELF' ]; then
            mv "$kdir/vmlinux.tmp" "$kdir/vmlinux"; return 0
        fi
        rm -f "$kdir/vmlinux.tmp"
    done
    note "could not extract an ELF vmlinux from vmlinuz; booting the bzImage (about 5 s slower)"
    touch "$kdir/vmlinux.none"
}

has_modules() {   # the cached kernel holds every module of MODULES
    local n
    for n in "${MODULES[@]}"; do grep -qx "${n//-/_}" "$1/modules.list" 2>/dev/null || return 1; done
}

prepare_kernel() {
    local pkg kdir tmp t0 ver f n
    pkg="$(resolve_kernel_pkg)"
    if [ -z "$pkg" ]; then
        local cached
        cached="$(ls -d "$CACHE"/kernel/linux-image-6.1.*-amd64 2>/dev/null | sort -V | tail -n1 || true)"
        [ -n "$cached" ] && [ -f "$cached/done" ] && has_modules "$cached" || die "cannot resolve the linux-image-6.1.*-amd64 package with apt-cache (run 'apt-get update'; or set HIL_KERNEL_PKG) and no kernel is cached in $CACHE/kernel"
        note "apt-cache cannot resolve the kernel package; using the cached $(basename "$cached")"
        KDIR="$cached"; extract_vmlinux "$KDIR"; return
    fi
    kdir="$CACHE/kernel/$pkg"
    if [ -f "$kdir/done" ] && has_modules "$kdir"; then KDIR="$kdir"; extract_vmlinux "$KDIR"; return; fi
    need_tool apt-get dpkg-deb xz
    rm -rf "$kdir"; mkdir -p "$kdir/modules"
    tmp="$(mktemp -d "$CACHE/tmp.kernel.XXXXXX")"
    t0="$(now)"
    note "downloading $pkg ..."
    if ! (cd "$tmp" && apt-get download -q -o APT::Sandbox::User=root "$pkg" >"$tmp/apt.log" 2>&1); then
        cat "$tmp/apt.log" >&2; rm -rf "$tmp"
        die "apt-get download $pkg failed (network or apt sources; see above)"
    fi
    note "downloaded $pkg in $(elapsed "$t0") s; extracting ..."
    dpkg-deb -x "$tmp"/*.deb "$tmp/x" || { rm -rf "$tmp"; die "dpkg-deb -x failed on $pkg"; }
    f="$(ls "$tmp"/x/boot/vmlinuz-* 2>/dev/null | head -n1)"
    [ -n "$f" ] || { rm -rf "$tmp"; die "no boot/vmlinuz-* in $pkg"; }
    ver="${f##*/vmlinuz-}"
    cp "$f" "$kdir/vmlinuz"
    index_modules "$tmp/x/lib/modules/$ver"
    for n in "${MODULES[@]}"; do add_module "$n"; done
    : > "$kdir/modules.list"
    for n in "${MODORDER[@]}"; do
        f="${MODPATH[$n]}"
        case "$f" in
            *.xz)  xz -dc "$f"   > "$kdir/modules/$n.ko" ;;
            *.zst) zstd -dc "$f" > "$kdir/modules/$n.ko" ;;
            *.gz)  gzip -dc "$f" > "$kdir/modules/$n.ko" ;;
            *)     cp "$f" "$kdir/modules/$n.ko" ;;
        esac
        echo "$n" >> "$kdir/modules.list"
    done
    echo "$ver" > "$kdir/version"
    rm -rf "$tmp"
    extract_vmlinux "$kdir"
    touch "$kdir/done"
    note "kernel $ver ready in $(elapsed "$t0") s (modules: ${MODORDER[*]})"
    KDIR="$kdir"
}

# --------------------------------------------------------------- busybox ----
prepare_busybox() {
    local bb="$CACHE/busybox"
    if [ -x "$bb" ]; then BUSYBOX="$bb"; return; fi
    if dpkg-query -W -f='${Status}' busybox-static 2>/dev/null | grep -q 'install ok installed' && [ -x /bin/busybox ]; then
        cp /bin/busybox "$bb"
    else
        need_tool apt-get dpkg-deb
        local tmp; tmp="$(mktemp -d "$CACHE/tmp.bb.XXXXXX")"
        note "busybox-static not installed; downloading it ..."
        (cd "$tmp" && apt-get download -q -o APT::Sandbox::User=root busybox-static >"$tmp/apt.log" 2>&1) \
            || { cat "$tmp/apt.log" >&2; rm -rf "$tmp"; die "apt-get download busybox-static failed"; }
        dpkg-deb -x "$tmp"/*.deb "$tmp/x"
        cp "$tmp/x/bin/busybox" "$bb"; rm -rf "$tmp"
    fi
    if ldd "$bb" >/dev/null 2>&1; then rm -f "$bb"; die "busybox is not statically linked (install busybox-static)"; fi
    BUSYBOX="$bb"
}

# Copies an executable and every shared library ldd lists (and the dynamic
# loader) into the tree $1, libraries at the same absolute path.
copy_with_libs() {
    local dest="$1" bin="$2" target="$3" out line lib
    mkdir -p "$dest$(dirname "$target")"
    cp -L "$bin" "$dest$target"; chmod +x "$dest$target"
    if ! out="$(ldd "$bin" 2>&1)"; then
        return 0   # static executable or script: nothing more to copy
    fi
    if grep -q 'not found' <<<"$out"; then
        echo "$out" >&2; die "ldd $bin: a shared library was not found"
    fi
    while IFS= read -r line; do
        lib=""
        case "$line" in
            *"=> /"*) lib="${line#*=> }"; lib="${lib%% (*}" ;;
            *"/"*)    lib="${line#"${line%%[![:space:]]*}"}"; lib="${lib%% (*}" ;;
        esac
        [ -n "$lib" ] || continue
        [ -e "$dest$lib" ] && continue
        mkdir -p "$dest$(dirname "$lib")"
        cp -L "$lib" "$dest$lib"
    done <<<"$out"
}

write_init() {
    cat > "$1" <<'EOF'
#!/bin/busybox sh
# HIL VM init: mounts, loads the CAN modules, creates vcan0, runs /hil/payload.sh.
/bin/busybox --install -s /bin
export PATH=/hil/bin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin
export HOME=/root LD_LIBRARY_PATH=/lib/x86_64-linux-gnu:/usr/lib/x86_64-linux-gnu:/usr/local/lib
mount -t proc proc /proc
mount -t sysfs sysfs /sys
mount -t devtmpfs devtmpfs /dev 2>/dev/null
mkdir -p /dev/pts /dev/shm /tmp /run /root
mount -t devpts devpts /dev/pts
mount -t tmpfs tmpfs /dev/shm
mount -t tmpfs tmpfs /tmp
mount -t tmpfs tmpfs /run
NONCE="$(cat /hil/nonce 2>/dev/null || echo none)"
fatal() { echo "HIL-FATAL-$NONCE $*"; sync; poweroff -f; sleep 5; }
echo "HIL-BOOTED-$NONCE uptime=$(cut -d' ' -f1 /proc/uptime) kernel=$(uname -r)"
for m in $(cat /lib/modules/hil/modules.list); do
    insmod "/lib/modules/hil/$m.ko" || fatal "insmod $m failed"
done
# The data port: hil-block NAME FILE writes FILE there (gzip + base64 between
# NAME-BEGIN and NAME-END); vm.sh prints it after the console's output.
HIL_DATA=""
for i in 1 2 3 4 5 6 7 8 9 10; do
    for p in /sys/class/virtio-ports/*; do
        [ "$(cat "$p/name" 2>/dev/null)" = hil.data ] && [ -e "/dev/${p##*/}" ] && HIL_DATA="/dev/${p##*/}"
    done
    [ -n "$HIL_DATA" ] && break
    sleep 0.2
done
[ -n "$HIL_DATA" ] || fatal "the virtio data port hil.data is missing"
export HIL_DATA
ip link set lo up
ip link set lo multicast on 2>/dev/null
ip route add 224.0.0.0/4 dev lo 2>/dev/null
if ! ip link add dev vcan0 type vcan 2>/tmp/ip.err; then
    cat /tmp/ip.err
    [ -x /sbin/ip.iproute2 ] && /sbin/ip.iproute2 link add dev vcan0 type vcan \
        || fatal "vcan0 missing: ip link add dev vcan0 type vcan failed"
fi
ip link set up vcan0 || fatal "vcan0 missing: ip link set up vcan0 failed"
[ -e /sys/class/net/vcan0 ] || fatal "vcan0 missing after ip link add"
echo "HIL-VCAN-$NONCE mtu=$(cat /sys/class/net/vcan0/mtu) state=$(cat /sys/class/net/vcan0/operstate)"
cd /hil
echo "HIL-BEGIN-$NONCE uptime=$(cut -d' ' -f1 /proc/uptime)"
sh /hil/payload.sh </dev/null
rc=$?
echo "HIL-DATA-END-$NONCE" > "$HIL_DATA"
echo "HIL-END-$NONCE rc=$rc uptime=$(cut -d' ' -f1 /proc/uptime)"
sync
poweroff -f
sleep 5
EOF
    chmod 755 "$1"
}

# One preparer at a time (parallel make or pytest runs share the cache); the
# lock is released before the VM runs, so VMs themselves run in parallel.
prepare_base() {
    mkdir -p "$CACHE"
    local lockfd
    exec {lockfd}>"$CACHE/.lock"
    flock "$lockfd"
    build_base
    exec {lockfd}>&-
}

build_base() {
    prepare_kernel
    prepare_busybox
    local key base stage
    key="$(basename "$KDIR")-v$BASE_VERSION-$(cksum < "$BUSYBOX" | cut -d' ' -f1)"
    # Uncompressed: the kernel rejects a raw cpio appended after a gzip one
    # ("invalid magic at start of compressed archive"), and raw unpacks faster.
    base="$CACHE/base-$key.cpio"
    if [ -f "$base" ]; then BASE="$base"; return; fi
    stage="$(mktemp -d "$CACHE/tmp.base.XXXXXX")"
    mkdir -p "$stage"/{bin,sbin,usr/bin,usr/sbin,proc,sys,dev,tmp,run,root,etc,hil/bin,lib/modules/hil}
    cp "$BUSYBOX" "$stage/bin/busybox"
    ln -s busybox "$stage/bin/sh"
    cp "$KDIR"/modules/*.ko "$KDIR/modules.list" "$stage/lib/modules/hil/"
    # iproute2's ip as a fallback in case busybox ip cannot make a vcan link.
    if [ -x /usr/sbin/ip ] || [ -x /sbin/ip ]; then
        copy_with_libs "$stage" "$(command -v ip || echo /sbin/ip)" /sbin/ip.iproute2
    fi
    echo "root:x:0:0:root:/root:/bin/sh" > "$stage/etc/passwd"
    echo "root:x:0:" > "$stage/etc/group"
    printf '127.0.0.1 localhost\n' > "$stage/etc/hosts"
    write_init "$stage/init"
    printf '#!/bin/sh\n# hil-block NAME FILE: FILE, gzip + base64, between NAME-BEGIN and NAME-END on the data port\n{ echo "$1-BEGIN"; gzip -c "$2" | base64; echo "$1-END"; } > "$HIL_DATA"\n' > "$stage/bin/hil-block"
    chmod 755 "$stage/bin/hil-block"
    "$PY" "$HERE/mkcpio.py" "$stage.cpio" "$stage" --chardev dev/console:5:1 --chardev dev/null:1:3
    mv "$stage.cpio" "$base"
    rm -rf "$stage"
    BASE="$base"
}

# ------------------------------------------------------------------- run ----
cmd_run() {
    local payload="" timeout=120 mem=512 smp=1 verbose=0 console=""
    local -a bins=() files=()
    while [ $# -gt 0 ]; do
        case "$1" in
            --payload) payload="${2:?--payload needs a file}"; shift 2 ;;
            --bin)     bins+=("${2:?--bin needs a file}"); shift 2 ;;
            --file)    files+=("${2:?--file needs SRC[:DEST]}"); shift 2 ;;
            --timeout) timeout="${2:?}"; shift 2 ;;
            --mem)     mem="${2:?}"; shift 2 ;;
            --smp)     smp="${2:?}"; shift 2 ;;
            --console) console="${2:?--console needs a file}"; shift 2 ;;
            --verbose|-v) verbose=1; shift ;;
            *) die "unknown argument '$1' (usage: vm.sh run --payload SCRIPT [--bin FILE ...] [--file SRC[:DEST] ...] [--timeout S])" ;;
        esac
    done
    [ -n "$payload" ] || die "run needs --payload SCRIPT"
    [ -f "$payload" ] || die "payload '$payload' not found"
    [[ "$timeout" =~ ^[0-9]+$ ]] || die "--timeout must be whole seconds"
    need_tool "$QEMU" ldd timeout flock
    local t_start; t_start="$(now)"
    prepare_base
    local t_prep; t_prep="$(elapsed "$t_start")"

    local run stage nonce b src dst
    run="$(mktemp -d "$CACHE/run.XXXXXX")"
    trap 'rm -rf "$run"' EXIT
    stage="$run/stage"
    mkdir -p "$stage/hil/bin"
    nonce="$(od -An -N6 -tx1 /dev/urandom | tr -d ' \n')"
    echo "$nonce" > "$stage/hil/nonce"
    cp "$payload" "$stage/hil/payload.sh"
    for b in "${bins[@]}"; do
        [ -f "$b" ] || die "--bin '$b' not found"
        copy_with_libs "$stage" "$b" "/hil/bin/$(basename "$b")"
    done
    for src in "${files[@]}"; do
        dst="/hil/$(basename "${src%%:*}")"
        if [[ "$src" == *:* ]]; then dst="${src#*:}"; src="${src%%:*}"; fi
        [ -e "$src" ] || die "--file '$src' not found"
        mkdir -p "$stage$(dirname "$dst")"
        cp -rL "$src" "$stage$dst"
    done
    "$PY" "$HERE/mkcpio.py" "$run/payload.cpio" "$stage"
    cat "$BASE" "$run/payload.cpio" > "$run/initrd"

    local log="$run/console.log" rc=0 t_boot
    t_boot="$(now)"
    local kimg="$KDIR/vmlinuz"
    [ -f "$KDIR/vmlinux" ] && [ "${HIL_KERNEL_IMAGE:-vmlinux}" = vmlinux ] && kimg="$KDIR/vmlinux"
    # clocksource=tsc: under TCG the guest picks HPET, and every clock_gettime
    # becomes a syscall with an emulated MMIO read; the TSC is read in the vDSO
    # (measured: the Puma 560 lockstep tick over vcan, firmware compute p50
    # 4.3 -> 2.2 ms). tsc=reliable: no watchdog against the slow HPET.
    local -a qemu=("$QEMU" -machine pc,accel=tcg -cpu max -smp "$smp" -m "$mem"
        -kernel "$kimg" -initrd "$run/initrd"
        -append "console=ttyS0 rdinit=/init panic=-1 quiet loglevel=3 mitigations=off clocksource=tsc tsc=reliable"
        -display none -monitor none -serial stdio -no-reboot -nodefaults -net none
        -device virtio-serial-pci,id=vser -chardev "file,id=hildata,path=$run/data.txt"
        -device virtserialport,bus=vser.0,chardev=hildata,name=hil.data)
    if [ "$verbose" = 1 ]; then
        timeout --kill-after=5 "$timeout" "${qemu[@]}" </dev/null 2>"$run/qemu.err" | tee "$log" >&2 || rc=$?
    else
        timeout --kill-after=5 "$timeout" "${qemu[@]}" </dev/null >"$log" 2>"$run/qemu.err" || rc=$?
    fi
    local t_vm; t_vm="$(elapsed "$t_boot")"
    tr -d '\r' < "$log" > "$log.txt"
    mkdir -p "$CACHE"; cp "$log.txt" "$CACHE/last-console.log"
    [ -z "$console" ] || cp "$log.txt" "$console"

    local booted end fatal
    booted="$(grep -a "^HIL-BOOTED-$nonce" "$log.txt" | head -n1 || true)"
    fatal="$(grep -a "^HIL-FATAL-$nonce" "$log.txt" | head -n1 || true)"
    end="$(grep -a "^HIL-END-$nonce rc=" "$log.txt" | tail -n1 || true)"
    tail_log() { echo "---- last lines of the serial console ($CACHE/last-console.log) ----" >&2; tail -n 30 "$log.txt" >&2; cat "$run/qemu.err" >&2; }
    if [ -z "$booted" ]; then
        tail_log
        if [ "$rc" = 124 ] || [ "$rc" = 137 ]; then
            echo "vm.sh: ERROR: the VM did not boot within $timeout s" >&2; exit 124
        fi
        die "the VM did not boot (qemu exit code $rc)"
    fi
    if [ -n "$fatal" ]; then tail_log; die "inside the VM: ${fatal#HIL-FATAL-$nonce }"; fi
    grep -aq "^HIL-VCAN-$nonce" "$log.txt" || { tail_log; die "vcan0 missing: the VM never reported it"; }
    # The payload's output: the lines between the markers.
    sed -n "/^HIL-BEGIN-$nonce/,/^HIL-END-$nonce/{/^HIL-BEGIN-$nonce/d;/^HIL-END-$nonce/d;p}" "$log.txt"
    # then what came on the data port, complete (its end marker) or not at all
    if [ -n "$end" ] && ! grep -aq "^HIL-DATA-END-$nonce" "$run/data.txt" 2>/dev/null; then
        tail_log; die "the data port's output is incomplete (no HIL-DATA-END marker)"
    fi
    grep -av "^HIL-DATA-END-$nonce" "$run/data.txt" 2>/dev/null || true
    if [ -z "$end" ]; then
        tail_log
        if [ "$rc" = 124 ] || [ "$rc" = 137 ]; then
            echo "vm.sh: ERROR: the payload did not finish within $timeout s" >&2; exit 124
        fi
        die "the VM stopped before the payload ended (qemu exit code $rc)"
    fi
    local prc up_boot up_begin up_end
    prc="$(sed -n 's/.* rc=\([0-9]*\).*/\1/p' <<<"$end")"
    up_boot="$(sed -n 's/.*uptime=\([0-9.]*\).*/\1/p' <<<"$booted")"
    up_begin="$(grep -a "^HIL-BEGIN-$nonce" "$log.txt" | sed -n 's/.*uptime=\([0-9.]*\).*/\1/p')"
    up_end="$(sed -n 's/.*uptime=\([0-9.]*\).*/\1/p' <<<"$end")"
    note "$(awk -v p="$t_prep" -v b="$up_boot" -v s="$up_begin" -v e="$up_end" -v v="$t_vm" -v t="$(elapsed "$t_start")" -v r="$prc" \
        'BEGIN { printf "payload rc=%s; prepare %.1f s, kernel boot to init %.1f s, to payload %.1f s, payload %.1f s, VM wall %.1f s, total %.1f s", r, p, b, s, e - s, v, t }')"
    exit "$prc"
}

case "${1:-}" in
    prepare) shift; need_tool ldd flock; prepare_base; note "cache ready: $KDIR, $BASE" ;;
    run)     shift; cmd_run "$@" ;;
    *) sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//' >&2; exit 2 ;;
esac
