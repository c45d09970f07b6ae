/* Bitwise CRC32: no 1 KB lookup table, the few hundred bytes hashed at boot
 * and on SAVE make speed irrelevant and flash precious. */
#include "crc32.h"

uint32_t crc32_update(uint32_t crc, uint8_t byte)
{
    crc ^= byte;
    for (uint8_t bit = 0; bit < 8u; bit++) {
        crc = (crc & 1u) ? (crc >> 1) ^ 0xEDB88320UL : crc >> 1;
    }
    return crc;
}
