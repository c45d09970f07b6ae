/* CRC32 as zlib computes it (IEEE, reflected, init and xorout 0xFFFFFFFF). */
#ifndef CRC32_H
#define CRC32_H

#include <stdint.h>

#define CRC32_INIT 0xFFFFFFFFUL

/* Feed one byte into a running CRC (start from CRC32_INIT). */
uint32_t crc32_update(uint32_t crc, uint8_t byte);

/* The final value of a running CRC. */
static inline uint32_t crc32_final(uint32_t crc) { return crc ^ 0xFFFFFFFFUL; }

#endif /* CRC32_H */
