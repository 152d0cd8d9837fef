#!/usr/bin/env python3
"""The host end of the SLCAN link for robotenis-slcan-link.elf: plays a
USB-serial CAN adapter (answers CR to Sn and O, z after each transmitted
standard frame) whose bus echoes every frame under id + 1. QEMU connects to
its Unix socket as UART1 (-serial chardev).

  tools/mcu/slcan_peer.py SOCKET IMAGE.elf [TIMEOUT_S]

Starts QEMU itself (after the socket listens) and returns the image's exit
status."""
import os
import socket
import subprocess
import sys
import tempfile


MAX_SOCKET_PATH = 100


def answer(line):
    """The adapter's answer to one line (without its CR)."""
    if line[:1] in (b"S", b"O", b"C"):
        return b"\r"
    if line[:1] == b"t" and len(line) >= 5:
        ident = int(line[1:4], 16)
        return b"z\r" + b"t%03X" % ((ident + 1) & 0x7FF) + line[4:] + b"\r"
    return b"\a"


def serve(conn):
    pending = b""
    while True:
        data = conn.recv(4096)
        if not data:
            return
        pending += data
        while b"\r" in pending:
            line, pending = pending.split(b"\r", 1)
            conn.sendall(answer(line))


def main():
    sock_path, image = sys.argv[1], sys.argv[2]
    if len(sock_path) > MAX_SOCKET_PATH:  # a Unix socket's path is short: fall back to the temporary directory
        sock_path = os.path.join(tempfile.gettempdir(), f"robotenis-slcan-{os.getpid()}.sock")
    timeout = int(sys.argv[3]) if len(sys.argv) > 3 else 60
    if os.path.exists(sock_path):
        os.unlink(sock_path)
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    server.bind(sock_path)
    server.listen(1)
    server.settimeout(timeout)
    qemu = subprocess.Popen(["qemu-system-arm", "-M", "mps2-an500", "-display", "none", "-monitor", "none",
                             "-serial", "stdio", "-chardev", f"socket,id=can,path={sock_path}",
                             "-serial", "chardev:can", "-semihosting-config", "enable=on,target=native",
                             "-icount", "shift=0,align=off,sleep=off", "-kernel", image],
                            stdin=subprocess.DEVNULL)
    try:
        conn, _ = server.accept()
        conn.settimeout(timeout)
        serve(conn)
        return qemu.wait(timeout=timeout)
    except (socket.timeout, subprocess.TimeoutExpired):
        print(f"slcan_peer: {image} did not finish within {timeout} s", file=sys.stderr)
        qemu.kill()
        return 124
    finally:
        server.close()
        os.unlink(sock_path)


if __name__ == "__main__":
    sys.exit(main())
