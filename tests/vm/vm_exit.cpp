// vm_exit CODE: ends the VM through QEMU's isa-debug-exit device (I/O port
// 0xf4). QEMU then exits with status (CODE << 1) | 1, which run_vm.sh maps
// back to pass or fail. Runs as init's child, as root, inside the VM only.
#include <sys/io.h>

#include <cstdio>
#include <cstdlib>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: vm_exit CODE (0..127)\n");
    return 2;
  }
  char* end = nullptr;
  const long code = std::strtol(argv[1], &end, 10);
  if (end == argv[1] || *end != '\0' || code < 0 || code > 127) {
    std::fprintf(stderr, "vm_exit: bad code '%s' (0..127)\n", argv[1]);
    return 2;
  }
  if (ioperm(0xf4, 4, 1) != 0) {
    std::perror("vm_exit: ioperm(0xf4)");
    return 1;
  }
  outb(static_cast<unsigned char>(code), 0xf4);
  // Only reached without the isa-debug-exit device.
  std::fprintf(stderr, "vm_exit: no isa-debug-exit device at port 0xf4\n");
  return 1;
}
