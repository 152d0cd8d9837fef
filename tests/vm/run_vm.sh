#!/usr/bin/env bash
# run_vm.sh: runs programs inside a small QEMU VM whose Linux kernel has CAN,
# with a virtual CAN interface vcan0 up (CAN FD capable, MTU 72), and reports
# their exit status. The dev and CI machines' own kernel has no CAN support;
# this is how the SocketCAN code is tested on a real kernel.
#
# Usage
#   run_vm.sh [options] -- PROG [ARGS...] [';;' PROG [ARGS...]]...
#   run_vm.sh [options] --commands FILE
#
# Commands
#   After `--`, commands are separated by the word ';;' (quote it in a shell)
#   or, equivalently, by --next (handy from CMake, where ';' splits lists).
#   PROG is a path on the host: it is copied to /bin/<basename> in the VM
#   (a dynamically linked program brings its shared libraries, found with
#   ldd). ARGS are passed as they are, quoted for the guest shell. A command
#   whose last word is '&' runs in the background.
#
#   With --commands FILE, each non-empty line that does not start with '#' is
#   one command in guest shell syntax (busybox ash). If its first word is an
#   executable file on the host (a path with a '/'), that file is copied in and
#   called by its basename. A line ending in '&' runs in the background.
#
#   Commands run in order, in /work (where --file copies go), as root, with
#   PATH=/bin:/sbin. The n-th background command's pid is in $BG<n> (BG1,
#   BG2, ...), so a later command may stop it: `kill -TERM $BG1`. When every
#   line has run, the script waits for the background commands. The run
#   passes when every command, foreground and background, exits 0 (so a
#   program stopped with kill must catch SIGTERM and exit 0). Example:
#   a plant in the background and the firmware in the foreground on vcan0:
#       run_vm.sh --cache build/host/vm-cache --file tools/data/m.csv -- \
#           build/host/bin/robotenis-plant --iface vcan0 '&' ';;' \
#           build/host/bin/robotenis-fw --iface vcan0 --motion /work/m.csv ';;' \
#           kill -TERM '$BG1'
#   (the last command is needed only if the plant does not end by itself).
#   Busybox applets (kill, ip, sleep, cat, ...) are in /bin of the VM; more
#   interfaces: a command `ip link add dev vcan1 type vcan`, then
#   `ip link set up vcan1`. From CMake: robotenis_add_vm_test() in vm_test.cmake.
#
# Options
#   --cache DIR      kernel cache (default: $ROBOTENIS_VM_CACHE, else ./vm-cache).
#                    The first run downloads Debian's linux-image package into
#                    it with apt-get download (never installing it) and keeps
#                    the kernel and the CAN modules; later runs reuse them.
#   --refresh        resolve and fetch the kernel package again
#   --prog PATH      copy one more program into /bin of the VM (repeatable)
#   --file SRC[:DST] copy a file into the VM, to DST (default /work/<basename>)
#   --module NAME    load one more kernel module (e.g. can-gw); repeatable
#   --timeout S      wall-clock limit of the whole VM run (default 180)
#   --memory SIZE    guest memory (default 512M)
#   --smp N          virtual CPUs (default 1)
#   --keep-initrd F  also write the initramfs to F (for debugging)
#   --quiet          print the guest output only when the run fails
#
# Exit status: 0 all commands passed; 1 a command failed; 2 the VM could not
# be set up, started, or did not report (no QEMU, no kernel package, timeout,
# kernel panic). It never reports a pass without running the commands.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
cache=${ROBOTENIS_VM_CACHE:-$PWD/vm-cache}
refresh=0
timeout_s=180
memory=512M
smp=1
keep_initrd=
quiet=0
progs=()
files=()
extra_modules=()
commands_file=
declare -a cmds=()   # one guest shell command per element

die() { echo "run_vm: $*" >&2; exit 2; }

# Quotes one word for the guest shell (POSIX single quotes), unless it is '&'.
squote() { local s=${1//\'/\'\\\'\'}; printf "'%s'" "$s"; }

# ---- arguments ---------------------------------------------------------------
while [ $# -gt 0 ]; do
  case "$1" in
    --cache) cache=$2; shift 2 ;;
    --refresh) refresh=1; shift ;;
    --prog) progs+=("$2"); shift 2 ;;
    --file) files+=("$2"); shift 2 ;;
    --module) extra_modules+=("$2"); shift 2 ;;
    --timeout) timeout_s=$2; shift 2 ;;
    --memory) memory=$2; shift 2 ;;
    --smp) smp=$2; shift 2 ;;
    --keep-initrd) keep_initrd=$2; shift 2 ;;
    --quiet) quiet=1; shift ;;
    --commands) commands_file=$2; shift 2 ;;
    --) shift; break ;;
    -h|--help) sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *) die "unknown option '$1' (see --help)" ;;
  esac
done

to_copy=()   # host programs to put into /bin
# Turns a host program path into its guest name, remembering to copy it.
guest_prog() {
  local p=$1
  if [[ "$p" == */* ]]; then
    [ -f "$p" ] && [ -x "$p" ] || die "program '$p' does not exist or is not executable"
    to_copy+=("$p")
    basename "$p"
  else
    printf '%s' "$p"   # a busybox applet or a --prog name
  fi
}

if [ $# -gt 0 ]; then
  [ -z "$commands_file" ] || die "give either --commands FILE or '-- PROG ...', not both"
  words=()
  flush() {
    [ ${#words[@]} -gt 0 ] || die "empty command between separators"
    local line bg=0
    if [ "${words[-1]}" = "&" ]; then bg=1; unset 'words[-1]'; fi
    [ ${#words[@]} -gt 0 ] || die "'&' without a command"
    line=$(guest_prog "${words[0]}")
    guest_prog "${words[0]}" >/dev/null
    local w
    for w in "${words[@]:1}"; do
      if [[ "$w" =~ ^\$BG[0-9]+$ ]]; then line+=" $w"; else line+=" $(squote "$w")"; fi
    done
    [ $bg -eq 1 ] && line+=" &"
    cmds+=("$line")
    words=()
  }
  for a in "$@"; do
    if [ "$a" = ";;" ] || [ "$a" = "--next" ]; then flush; else words+=("$a"); fi
  done
  flush
elif [ -n "$commands_file" ]; then
  [ -f "$commands_file" ] || die "commands file '$commands_file' not found"
  while IFS= read -r line || [ -n "$line" ]; do
    [[ "$line" =~ ^[[:space:]]*(#|$) ]] && continue
    read -r first rest <<<"$line"
    if [[ "$first" == */* ]] && [ -f "$first" ]; then
      [ -x "$first" ] || die "'$first' in $commands_file is not executable"
      to_copy+=("$first")
      line="$(basename "$first") $rest"
    fi
    cmds+=("$line")
  done <"$commands_file"
fi
[ ${#cmds[@]} -gt 0 ] || die "no command to run (see --help)"
for p in "${progs[@]+"${progs[@]}"}"; do
  [ -f "$p" ] && [ -x "$p" ] || die "--prog '$p' does not exist or is not executable"
  to_copy+=("$p")
done

# ---- tools -------------------------------------------------------------------
qemu=$(command -v qemu-system-x86_64 || true)
[ -n "$qemu" ] || die "qemu-system-x86_64 not found: install the Debian package qemu-system-x86"
busybox=
for b in /bin/busybox /usr/bin/busybox; do
  if [ -x "$b" ] && ! ldd "$b" >/dev/null 2>&1; then busybox=$b; break; fi
done
[ -n "$busybox" ] || die "no statically linked busybox: install the Debian package busybox-static"
for t in cpio gzip apt-get apt-cache dpkg flock timeout; do
  command -v $t >/dev/null || die "'$t' not found"
done
cxx=${VM_CXX:-${CXX:-c++}}

# ---- kernel: Debian's linux-image package, downloaded, never installed --------
mkdir -p "$cache"
cache=$(cd "$cache" && pwd)
exec 9>"$cache/.lock"
flock 9   # one fetch at a time when several builds share the cache

fetch_kernel() {
  local pkg deb ver kdir tmp
  # The metapackage depends on the real image, e.g. linux-image-6.1.0-58-amd64.
  # (Not -cloud-amd64: the cloud kernel has CAN disabled.)
  pkg=$(apt-cache depends linux-image-amd64 2>/dev/null |
        awk '/Depends: linux-image-[0-9].*-amd64$/ {print $2; exit}')
  if [ -z "$pkg" ]; then
    echo "run_vm: apt knows no linux-image-amd64; running apt-get update" >&2
    apt-get update -qq >&2 || true
    pkg=$(apt-cache depends linux-image-amd64 2>/dev/null |
          awk '/Depends: linux-image-[0-9].*-amd64$/ {print $2; exit}')
  fi
  [ -n "$pkg" ] || die "cannot resolve the kernel behind linux-image-amd64 (apt-cache depends); is a Debian package mirror reachable?"
  case "$pkg" in *cloud*) die "resolved '$pkg', a cloud kernel without CAN" ;; esac
  ver=$(apt-cache show "$pkg" 2>/dev/null | awk '/^Version:/ {print $2; exit}')
  deb=$(ls "$cache/${pkg}_"*.deb 2>/dev/null | head -n1 || true)
  if [ -z "$deb" ]; then
    echo "run_vm: downloading $pkg $ver into $cache" >&2
    if ! (cd "$cache" && apt-get download -q "$pkg" >&2 2>/dev/null); then
      apt-get update -qq >&2 || true
      (cd "$cache" && apt-get download -q "$pkg" >&2) ||
        die "apt-get download $pkg failed: no kernel package reachable"
    fi
    deb=$(ls "$cache/${pkg}_"*.deb 2>/dev/null | head -n1 || true)
    [ -n "$deb" ] || die "apt-get download $pkg left no .deb in $cache"
  fi
  tmp=$(mktemp -d "$cache/extract.XXXXXX")
  dpkg -x "$deb" "$tmp" || { rm -rf "$tmp"; die "dpkg -x $deb failed"; }
  local vmlinuz moddir
  vmlinuz=$(ls "$tmp"/boot/vmlinuz-* 2>/dev/null | head -n1 || true)
  moddir=$(ls -d "$tmp"/lib/modules/*/ 2>/dev/null | head -n1 || true)
  [ -n "$vmlinuz" ] && [ -n "$moddir" ] || { rm -rf "$tmp"; die "$deb holds no vmlinuz or modules"; }
  kdir="$cache/${pkg#linux-image-}"
  rm -rf "$kdir"; mkdir -p "$kdir/modules"
  cp "$vmlinuz" "$kdir/vmlinuz"
  cp "$tmp"/boot/config-* "$kdir/config" 2>/dev/null || true
  # The CAN subsystem and CAN drivers; decompressed here, so that busybox
  # insmod loads them whatever compression the package uses.
  local ko
  while IFS= read -r ko; do
    case "$ko" in
      *.ko) cp "$ko" "$kdir/modules/" ;;
      *.ko.xz) xz -dc "$ko" >"$kdir/modules/$(basename "${ko%.xz}")" ;;
      *.ko.zst) zstd -qdc "$ko" >"$kdir/modules/$(basename "${ko%.zst}")" ;;
      *.ko.gz) gzip -dc "$ko" >"$kdir/modules/$(basename "${ko%.gz}")" ;;
    esac
  done < <(find "$moddir/kernel/net/can" "$moddir/kernel/drivers/net/can" -name '*.ko*' 2>/dev/null)
  rm -rf "$tmp"
  [ -f "$kdir/modules/can.ko" ] || die "$pkg has no can.ko: a kernel without CAN support"
  echo "$pkg $ver" >"$kdir/package"
  echo "$(basename "$kdir")" >"$cache/kernel"
}

kdir=
if [ $refresh -eq 0 ] && [ -f "$cache/kernel" ] && [ -f "$cache/$(cat "$cache/kernel")/package" ]; then
  kdir="$cache/$(cat "$cache/kernel")"
else
  fetch_kernel
  kdir="$cache/$(cat "$cache/kernel")"
fi
exit_src=$here/vm_exit.cpp
exit_bin=$cache/vm_exit
if [ ! -x "$exit_bin" ] || [ "$exit_src" -nt "$exit_bin" ]; then
  "$cxx" -std=c++17 -O2 -static -o "$exit_bin.tmp" "$exit_src" ||
    die "cannot build the static helper vm_exit with $cxx"
  mv "$exit_bin.tmp" "$exit_bin"
fi
flock -u 9

# Module dependencies, from each module's own .modinfo "depends=" field (the
# package ships no modules.dep: depmod writes it on installation).
mod_file() {  # module name (dashes or underscores) -> path in $kdir/modules
  local want=${1//_/-} f n
  for f in "$kdir"/modules/*.ko; do
    n=$(basename "$f" .ko); n=${n//_/-}
    if [ "$n" = "$want" ]; then printf '%s' "$f"; return 0; fi
  done
  return 1
}
load_order=()
add_module() {
  local f deps d m
  f=$(mod_file "$1") || die "kernel module '$1' not found in $kdir/modules"
  for m in "${load_order[@]+"${load_order[@]}"}"; do [ "$m" = "$f" ] && return 0; done
  deps=$(tr '\0' '\n' <"$f" | sed -n 's/^depends=//p' | head -n1)
  for d in ${deps//,/ }; do add_module "$d"; done
  load_order+=("$f")
}
for m in can can-raw can-dev vcan "${extra_modules[@]+"${extra_modules[@]}"}"; do add_module "$m"; done

# ---- initramfs ---------------------------------------------------------------
work=$(mktemp -d "${TMPDIR:-/tmp}/robotenis-vm.XXXXXX")
trap 'rm -rf "$work"' EXIT
root=$work/root
mkdir -p "$root"/{bin,sbin,proc,sys,dev,tmp,run,work,etc/vm,lib/modules}
cp "$busybox" "$root/bin/busybox"
ln -s busybox "$root/bin/sh"

cp "$exit_bin" "$root/bin/vm_exit"

copy_with_libs() {  # host program -> /bin, its shared libraries to their own paths
  local p=$1 lib
  cp -L "$p" "$root/bin/$(basename "$p")"
  if ldd "$p" >/dev/null 2>&1; then
    while IFS= read -r lib; do
      [ -n "$lib" ] || continue
      mkdir -p "$root$(dirname "$lib")"
      cp -L "$lib" "$root$lib"
    done < <(ldd "$p" | awk '/=> \// {print $3} /^[[:space:]]*\/[^ ]+ \(0x/ {print $1}')
  fi
}
for p in "${to_copy[@]+"${to_copy[@]}"}"; do copy_with_libs "$p"; done

for spec in "${files[@]+"${files[@]}"}"; do
  src=${spec%%:*}
  if [ "$src" = "$spec" ]; then dst=/work/$(basename "$src"); else dst=${spec#*:}; fi
  [ -e "$src" ] || die "--file '$src' not found"
  mkdir -p "$root$(dirname "$dst")"
  cp -rL "$src" "$root$dst"
done

: >"$root/etc/vm/modules"
for f in "${load_order[@]}"; do
  cp "$f" "$root/lib/modules/"
  basename "$f" >>"$root/etc/vm/modules"
done

# The generated command list: each line is run in a subshell by eval, so that
# quoting in the commands behaves as in a shell script.
{
  echo "# generated by run_vm.sh"
  n=0; nbg=0
  for c in "${cmds[@]}"; do
    n=$((n + 1))
    if [[ "$c" =~ [[:space:]]*\&[[:space:]]*$ ]]; then
      nbg=$((nbg + 1))
      body=${c%&*}
      printf 'vm_bg %d %d %s\n' "$n" "$nbg" "$(squote "$body")"
    else
      printf 'vm_fg %d %s\n' "$n" "$(squote "$c")"
    fi
  done
} >"$root/etc/vm/commands"
cp "$here/init.sh" "$root/init"
chmod 755 "$root/init"

initrd=$work/initrd.gz
(cd "$root" && find . | LC_ALL=C sort | cpio --quiet -o -H newc -R 0:0 | gzip -1 >"$initrd")
[ -z "$keep_initrd" ] || cp "$initrd" "$keep_initrd"

# ---- run ---------------------------------------------------------------------
log=$work/console.log
echo "run_vm: kernel $(cat "$kdir/package"), ${#cmds[@]} command(s), timeout ${timeout_s}s" >&2
start=$(date +%s.%N)
set +e
timeout -k 5 "$timeout_s" "$qemu" \
  -accel tcg -m "$memory" -smp "$smp" -nographic -no-reboot -nic none \
  -device isa-debug-exit,iobase=0xf4,iosize=0x04 \
  -kernel "$kdir/vmlinuz" -initrd "$initrd" \
  -append "console=ttyS0 quiet loglevel=3 panic=-1 rdinit=/init" \
  </dev/null >"$log" 2>&1
rc=$?
set -e
end=$(date +%s.%N)
elapsed=$(awk -v a="$start" -v b="$end" 'BEGIN {printf "%.1f", b - a}')

# QEMU exits with (code << 1) | 1 after vm_exit CODE.
case $rc in
  1) verdict=pass ;;
  3) verdict=fail ;;
  5) verdict=setup ;;
  124|137) verdict=timeout ;;
  *) verdict=noreport ;;
esac
if [ $quiet -eq 0 ] || [ $verdict != pass ]; then
  # Without the terminal control sequences of the firmware and the console.
  sed -e 's/\x1b\[[0-9;?]*[A-Za-z]//g' -e 's/\x1bc//g' -e 's/\r$//' "$log"
fi
case $verdict in
  pass) echo "run_vm: all ${#cmds[@]} command(s) passed in the VM (${elapsed} s)"; exit 0 ;;
  fail) echo "run_vm: FAILED: a command failed in the VM (${elapsed} s)" >&2; exit 1 ;;
  setup) echo "run_vm: FAILED: the VM could not set up CAN (modules or vcan0), see above (${elapsed} s)" >&2; exit 2 ;;
  timeout) echo "run_vm: FAILED: the VM did not finish within ${timeout_s} s" >&2; exit 2 ;;
  *) echo "run_vm: FAILED: the VM ended without reporting a result (QEMU exit $rc), see above" >&2; exit 2 ;;
esac
