/* On the host "flash" is ordinary const memory; the accessors are plain reads. */
#ifndef HAL_FLASH_H
#define HAL_FLASH_H

#include <stdint.h>

#define FLASH_ATTR
#define FSTR(s) (s)
#define flash_read_u8(p) (*(const uint8_t *)(p))
#define flash_read_u16(p) (*(const uint16_t *)(p))
#define flash_read_u32(p) (*(const uint32_t *)(p))
#define flash_read_ptr(p) ((const void *)*(p))

#endif /* HAL_FLASH_H */
