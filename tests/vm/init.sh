#!/bin/sh
# /init of the test VM that run_vm.sh builds: mounts the kernel file systems,
# loads the CAN modules, brings up vcan0, runs the commands listed in
# /etc/vm/commands and reports through vm_exit (QEMU's isa-debug-exit):
#   0 every command exited 0, 1 a command failed, 2 the CAN set-up failed.
export PATH=/bin:/sbin
/bin/busybox --install -s /bin
mount -t proc proc /proc
mount -t sysfs sysfs /sys
mount -t devtmpfs devtmpfs /dev 2>/dev/null || mdev -s
mount -t tmpfs tmpfs /tmp
mount -t tmpfs tmpfs /run

setup_failed() {
  echo "vm: SET-UP FAILED: $*"
  vm_exit 2
  poweroff -f
}

for m in $(cat /etc/vm/modules); do
  insmod "/lib/modules/$m" || setup_failed "insmod $m"
done
ip link set lo up
ip link add dev vcan0 type vcan || setup_failed "ip link add dev vcan0 type vcan"
ip link set vcan0 mtu 72 || setup_failed "ip link set vcan0 mtu 72 (CAN FD)"
ip link set up vcan0 || setup_failed "ip link set up vcan0"
echo "vm: kernel $(uname -r), vcan0 up"

failed=0
ran=0
bg_pids=""
bg_names=""

vm_fg() {  # vm_fg N COMMAND
  echo "vm: [$1] \$ $2"
  (cd /work && eval "$2")
  rc=$?
  ran=$((ran + 1))
  if [ $rc -ne 0 ]; then
    echo "vm: [$1] exit status $rc"
    failed=$((failed + 1))
  fi
}

vm_bg() {  # vm_bg N K COMMAND: the K-th background command, pid in $BG<K>
  echo "vm: [$1] \$ $3 &"
  # exec: $BG<K> is then the program itself, so `kill -TERM $BG<K>` reaches it.
  (cd /work && eval "exec $3") &
  eval "BG$2=$!"
  bg_pids="$bg_pids $!"
  bg_names="$bg_names $1"
}

. /etc/vm/commands

set -- $bg_names
for pid in $bg_pids; do
  wait "$pid"
  rc=$?
  ran=$((ran + 1))
  if [ $rc -ne 0 ]; then
    echo "vm: [$1] (background) exit status $rc"
    failed=$((failed + 1))
  fi
  shift
done

echo "vm: $((ran - failed)) passed, $failed failed"
if [ $failed -eq 0 ]; then vm_exit 0; else vm_exit 1; fi
poweroff -f
