#include "table_lookup.h"

#include "crc32.h"
#include "hal_flash.h"
#include "jump_table.h"

static uint32_t boot_crc;

uint16_t table_lookup(uint16_t target)
{
    uint8_t lo = 0;
    uint8_t hi = JUMP_TABLE_POINTS - 1u;
    if (target <= flash_read_u16(&jump_table_apex[0])) {
        return flash_read_u16(&jump_table_angle[0]);
    }
    if (target >= flash_read_u16(&jump_table_apex[hi])) {
        return flash_read_u16(&jump_table_angle[hi]);
    }
    while ((uint8_t)(hi - lo) > 1u) {
        uint8_t mid = (uint8_t)((lo + hi) >> 1);
        if (target >= flash_read_u16(&jump_table_apex[mid])) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    uint32_t step = (uint16_t)(target - flash_read_u16(&jump_table_apex[lo]));
    uint32_t product = step * flash_read_u32(&jump_table_slope[lo]) +
                       (1UL << (JUMP_TABLE_SLOPE_SHIFT - 1u));
    return (uint16_t)(flash_read_u16(&jump_table_angle[lo]) +
                      (uint16_t)(product >> JUMP_TABLE_SLOPE_SHIFT));
}

static uint32_t crc_u16(uint32_t crc, uint16_t v)
{
    crc = crc32_update(crc, (uint8_t)v);
    return crc32_update(crc, (uint8_t)(v >> 8));
}

uint32_t table_crc(void)
{
    uint32_t crc = crc_u16(CRC32_INIT, JUMP_TABLE_POINTS);
    for (uint8_t i = 0; i < JUMP_TABLE_POINTS; i++) {
        crc = crc_u16(crc, flash_read_u16(&jump_table_apex[i]));
        crc = crc_u16(crc, flash_read_u16(&jump_table_angle[i]));
    }
    for (uint8_t i = 0; i + 1u < JUMP_TABLE_POINTS; i++) {
        uint32_t slope = flash_read_u32(&jump_table_slope[i]);
        crc = crc_u16(crc, (uint16_t)slope);
        crc = crc_u16(crc, (uint16_t)(slope >> 16));
    }
    return crc32_final(crc);
}

bool table_init(void)
{
    boot_crc = table_crc();
    return table_ok();
}

bool table_ok(void) { return boot_crc == JUMP_TABLE_CRC32; }
uint32_t table_crc_at_boot(void) { return boot_crc; }
