/* QEMU mps2-an505 (ARM IoTKit / SSE-200 with a Cortex-M33), secure world.
 * QEMU boots the CPU in the secure state with VTOR_S = 0x1000_0000 (the machine's init-svtor),
 * so the image lives in the secure alias of SSRAM1 (4 MiB at 0x0000_0000, secure alias 0x1000_0000)
 * and uses the secure alias of SSRAM2 (2 MiB at 0x2800_0000, secure alias 0x3800_0000) for data.
 * `qemu-system-arm -kernel app.elf` loads the ELF segments at these addresses. */
MEMORY
{
  FLASH : ORIGIN = 0x10000000, LENGTH = 4M
  RAM   : ORIGIN = 0x38000000, LENGTH = 2M
}
