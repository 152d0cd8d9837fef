#!/usr/bin/env bash
# Checks MCU images for what they must not carry: no heap (malloc, free,
# realloc, calloc, _sbrk and their reentrant forms, operator new), no
# exceptions (__cxa_throw, __cxa_allocate_exception), neither in the ELF's
# symbols nor anywhere in the link map (where the C library's members pulled
# in for a symbol are listed even when the linker drops them later).
#   tools/mcu/check_image.sh IMAGE.elf...   (each with IMAGE.map beside it)
set -euo pipefail
command -v arm-none-eabi-nm >/dev/null || { echo "check_image: arm-none-eabi-nm not found (install binutils-arm-none-eabi)" >&2; exit 1; }
FORBIDDEN='malloc|free|realloc|calloc|_sbrk|_malloc_r|_free_r|_realloc_r|_calloc_r|_sbrk_r|_Znwj|_Znaj|_Znwm|_Znam|__cxa_throw|__cxa_allocate_exception'
status=0
for elf in "$@"; do
  map="${elf%.elf}.map"
  [ -f "$elf" ] && [ -f "$map" ] || { echo "check_image: $elf or $map missing: run tools/mcu/build.sh" >&2; exit 1; }
  syms=$(arm-none-eabi-nm "$elf" | awk '{print $NF}' | grep -xE "$FORBIDDEN" || true)
  in_map=$(grep -owE "$FORBIDDEN" "$map" | sort -u | tr '\n' ' ' || true)
  if [ -n "$syms" ] || [ -n "$in_map" ]; then
    echo "FAIL $(basename "$elf"): heap or exception symbols: ${syms//$'\n'/ } ${in_map}" >&2
    status=1
  else
    echo "PASS $(basename "$elf"): no heap, no exceptions (symbols and link map)"
  fi
done
exit $status
