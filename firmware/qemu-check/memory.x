/* QEMU's MPS2 boards (mps2-an386, Cortex-M4F; mps2-an500, Cortex-M7): 4 MB of SSRAM
   for the code at 0, 4 MB for the data at 0x2000_0000. */
MEMORY
{
  FLASH : ORIGIN = 0x00000000, LENGTH = 4M
  RAM : ORIGIN = 0x20000000, LENGTH = 4M
}
