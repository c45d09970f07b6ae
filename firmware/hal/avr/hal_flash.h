/* Constants in program memory on AVR: tables and reply strings cost no RAM. */
#ifndef HAL_FLASH_H
#define HAL_FLASH_H

#include <avr/pgmspace.h>

#define FLASH_ATTR PROGMEM
#define FSTR(s) PSTR(s)
#define flash_read_u8(p) pgm_read_byte(p)
#define flash_read_u16(p) pgm_read_word(p)
#define flash_read_u32(p) pgm_read_dword(p)
#define flash_read_ptr(p) ((const void *)pgm_read_word(p))

#endif /* HAL_FLASH_H */
