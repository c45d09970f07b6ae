#include "table_lookup.h"

#include "crc32.h"
#include "hal_flash.h"
#include "jump_table.h"

static uint32_t boot_crc;

/* The 1-D lookup over points first..last (one row of the table). */
static uint16_t row_lookup(uint8_t first, uint8_t last, uint16_t target)
{
    uint8_t lo = first;
    uint8_t hi = last;
    if (target <= flash_read_u16(&jump_table_apex[lo])) {
        return flash_read_u16(&jump_table_angle[lo]);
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

uint16_t table_lookup(uint16_t target)
{
#ifdef JUMP_TABLE_PRESSURES
    /* a 2-D table's first row (its lowest pressure) */
    return row_lookup(0u, (uint8_t)(flash_read_u8(&jump_table_row[1]) - 1u), target);
#else
    return row_lookup(0u, JUMP_TABLE_POINTS - 1u, target);
#endif
}

static uint32_t crc_u16(uint32_t crc, uint16_t v)
{
    crc = crc32_update(crc, (uint8_t)v);
    return crc32_update(crc, (uint8_t)(v >> 8));
}

static uint32_t crc_u32(uint32_t crc, uint32_t v)
{
    crc = crc_u16(crc, (uint16_t)v);
    return crc_u16(crc, (uint16_t)(v >> 16));
}

uint32_t table_crc(void)
{
    uint32_t crc = crc_u16(CRC32_INIT, JUMP_TABLE_POINTS);
    for (uint8_t i = 0; i < JUMP_TABLE_POINTS; i++) {
        crc = crc_u16(crc, flash_read_u16(&jump_table_apex[i]));
        crc = crc_u16(crc, flash_read_u16(&jump_table_angle[i]));
    }
    for (uint8_t i = 0; i + 1u < JUMP_TABLE_POINTS; i++) {
        crc = crc_u32(crc, flash_read_u32(&jump_table_slope[i]));
    }
#ifdef JUMP_TABLE_PRESSURES
    crc = crc_u16(crc, JUMP_TABLE_PRESSURES);
    for (uint8_t j = 0; j < JUMP_TABLE_PRESSURES; j++) {
        crc = crc_u16(crc, flash_read_u8(&jump_table_row[j]));
        crc = crc_u16(crc, flash_read_u16(&jump_table_pressure[j]));
        crc = crc_u16(crc, flash_read_u16(&jump_table_row_margin[j]));
        crc = crc_u16(crc, flash_read_u16(&jump_table_row_min[j]));
        crc = crc_u16(crc, flash_read_u16(&jump_table_row_max[j]));
    }
    for (uint8_t j = 0; j + 1u < JUMP_TABLE_PRESSURES; j++) {
        crc = crc_u32(crc, flash_read_u32(&jump_table_pressure_inv[j]));
    }
#endif
    return crc32_final(crc);
}

bool table_init(void)
{
    boot_crc = table_crc();
    return table_ok();
}

bool table_ok(void) { return boot_crc == JUMP_TABLE_CRC32; }
uint32_t table_crc_at_boot(void) { return boot_crc; }

#ifdef JUMP_TABLE_PRESSURES
bool table_at_pressure(uint16_t kpa_tenths, table_at_t *at)
{
    if (kpa_tenths < flash_read_u16(&jump_table_pressure[0])) {
        return false;
    }
    uint8_t j = 0;
    while (j + 2u < JUMP_TABLE_PRESSURES &&
           kpa_tenths >= flash_read_u16(&jump_table_pressure[j + 1u])) {
        j++;
    }
    uint16_t base = flash_read_u16(&jump_table_pressure[j]);
    uint16_t top = flash_read_u16(&jump_table_pressure[j + 1u]);
    at->row = j;
    if (kpa_tenths >= top) {
        at->frac = TABLE_FRAC_ONE; /* at or above the highest row: that row */
    } else {
        uint32_t scaled = (uint32_t)(kpa_tenths - base) * flash_read_u32(&jump_table_pressure_inv[j]);
        at->frac = (uint16_t)((scaled + (1UL << (TABLE_INV_SHIFT - TABLE_FRAC_SHIFT - 1u))) >>
                              (TABLE_INV_SHIFT - TABLE_FRAC_SHIFT));
    }
    return true;
}

uint16_t table_lerp(uint16_t a, uint16_t b, uint16_t frac)
{
    if (b >= a) {
        return (uint16_t)(a + (uint16_t)(((uint32_t)(b - a) * frac + TABLE_FRAC_HALF) >>
                                         TABLE_FRAC_SHIFT));
    }
    return (uint16_t)(a - (uint16_t)(((uint32_t)(a - b) * frac + TABLE_FRAC_HALF) >>
                                     TABLE_FRAC_SHIFT));
}

static uint16_t row_pair(const uint16_t *column, const table_at_t *at)
{
    return table_lerp(flash_read_u16(&column[at->row]), flash_read_u16(&column[at->row + 1u]),
                      at->frac);
}

uint16_t table_margin_at(const table_at_t *at) { return row_pair(jump_table_row_margin, at); }
uint16_t table_min_obstacle_at(const table_at_t *at) { return row_pair(jump_table_row_min, at); }
uint16_t table_max_obstacle_at(const table_at_t *at) { return row_pair(jump_table_row_max, at); }

/* Where `target` lies in a row's apex range scaled to another's: the target's
 * place between lo and hi (Q16) carried to first..last's own range. */
static uint16_t row_scale(uint32_t place, uint8_t first, uint8_t last)
{
    uint16_t lo = flash_read_u16(&jump_table_apex[first]);
    uint16_t span = (uint16_t)(flash_read_u16(&jump_table_apex[last]) - lo);
    return (uint16_t)(lo + (uint16_t)((place * span + TABLE_PLACE_HALF) >> TABLE_PLACE_SHIFT));
}

uint16_t table_lookup_at(const table_at_t *at, uint16_t target)
{
    uint8_t first = flash_read_u8(&jump_table_row[at->row]);
    uint8_t split = flash_read_u8(&jump_table_row[at->row + 1u]);
    uint8_t last = (uint8_t)(flash_read_u8(&jump_table_row[at->row + 2u]) - 1u);
    uint16_t lo = table_lerp(flash_read_u16(&jump_table_apex[first]),
                             flash_read_u16(&jump_table_apex[split]), at->frac);
    uint16_t hi = table_lerp(flash_read_u16(&jump_table_apex[split - 1u]),
                             flash_read_u16(&jump_table_apex[last]), at->frac);
    uint32_t place = 0; /* the one division of a 2-D lookup (about 600 cycles on the AVR) */
    if (target >= hi) {
        place = TABLE_PLACE_ONE;
    } else if (target > lo) {
        place = ((uint32_t)(target - lo) << TABLE_PLACE_SHIFT) / (uint16_t)(hi - lo);
    }
    uint8_t split_last = (uint8_t)(split - 1u);
    uint16_t low = row_lookup(first, split_last, row_scale(place, first, split_last));
    uint16_t high = row_lookup(split, last, row_scale(place, split, last));
    return table_lerp(low, high, at->frac);
}
#endif
