/* STM32F405 memory map (RM0090 section 2.3). */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 896K  /* sectors 0-10; sector 11 is the config */
  CONFIG (r)  : ORIGIN = 0x080E0000, LENGTH = 128K  /* hal/stm32f4 flash.hpp: never linked into */
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
  CCM   (rw)  : ORIGIN = 0x10000000, LENGTH = 64K
}

