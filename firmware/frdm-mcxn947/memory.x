/* NXP MCXN947 (FRDM-MCXN947), Cortex-M33 core 0.
 * 2 MiB internal flash at 0x0000_0000 (the boot ROM starts an image whose vector table is there).
 * SRAM banks RAMA..RAMH are contiguous from 0x2000_0000 (416 KiB); 128 KiB are more than the
 * controller loop needs and stay inside the banks that are powered after reset. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 2M
  RAM   : ORIGIN = 0x20000000, LENGTH = 128K
}
