/*
 * EEPROM image: version (u8), key count (u8), each value (u16 LE), then the
 * CRC32 of all preceding bytes (u32 LE). Anything that does not check out
 * (version, count, CRC, a value out of bounds) loads the defaults instead.
 */
#include "settings.h"

#include "crc32.h"
#include "hal.h"
#include "hal_flash.h"
#include "jump_table.h"
#include "parse.h"

typedef struct {
    const char *name;
    uint16_t fallback;
    uint16_t lo;
    uint16_t hi;
} setting_info_t;

#define SETTING_NAME(id, key, fallback, lo, hi) static const char name_##id[] FLASH_ATTR = key;
SETTING_LIST(SETTING_NAME)
#undef SETTING_NAME

#define SETTING_ROW(id, key, fallback, lo, hi) {name_##id, fallback, lo, hi},
static const setting_info_t info[SETTING_COUNT] FLASH_ATTR = {SETTING_LIST(SETTING_ROW)};
#undef SETTING_ROW

#define IMAGE_VALUES 2u
#define IMAGE_CRC (IMAGE_VALUES + 2u * SETTING_COUNT)

static uint16_t values[SETTING_COUNT];

const char *settings_name(setting_t key) { return flash_read_ptr(&info[key].name); }
uint16_t settings_min(setting_t key) { return flash_read_u16(&info[key].lo); }
uint16_t settings_max(setting_t key) { return flash_read_u16(&info[key].hi); }
uint16_t settings_get(setting_t key) { return values[key]; }

static uint32_t settle_max_of(const uint16_t *v)
{
    uint32_t travel = (uint32_t)(v[SETTING_SERVO_MAX_DEG] - v[SETTING_SERVO_MIN_DEG]);
    return v[SETTING_SETTLE_BASE_MS] + (uint32_t)v[SETTING_SETTLE_MS_PER_DEG] * travel;
}

uint32_t settings_settle_max_ms(void) { return settle_max_of(values); }

/* The rules between keys. Timing: a JUMP primes for max(prime, settle) and an
 * abort may then need one more full servo travel before it vents; all of it
 * must fit in the priming timeout. */
static settings_result_t values_check(const uint16_t *v)
{
    for (uint8_t k = 0; k < SETTING_COUNT; k++) {
        if (v[k] < settings_min((setting_t)k) || v[k] > settings_max((setting_t)k)) {
            return SETTINGS_RANGE;
        }
    }
    if (v[SETTING_SERVO_MIN_US] >= v[SETTING_SERVO_MAX_US] ||
        v[SETTING_SERVO_MIN_DEG] >= v[SETTING_SERVO_MAX_DEG] ||
        v[SETTING_PRESSURE_ZERO_MV] >= v[SETTING_PRESSURE_FULL_MV]) {
        return SETTINGS_ORDER;
    }
    uint32_t settle = settle_max_of(v);
    uint32_t prime = v[SETTING_PRIME_MS] > settle ? v[SETTING_PRIME_MS] : settle;
#ifdef JUMP_TABLE_PRESSURES
    /* A 2-D table re-aims the servo at the end of priming (supply.c): one more
     * travel with the valve at SUPPLY before an abort's. */
    prime += settle;
#endif
    return prime + settle <= v[SETTING_PRIME_TIMEOUT_MS] ? SETTINGS_OK : SETTINGS_TIMING;
}

settings_result_t settings_set(setting_t key, uint32_t value)
{
    if (value < settings_min(key) || value > settings_max(key)) {
        return SETTINGS_RANGE;
    }
    uint16_t trial[SETTING_COUNT];
    for (uint8_t k = 0; k < SETTING_COUNT; k++) {
        trial[k] = values[k];
    }
    trial[key] = (uint16_t)value;
    settings_result_t result = values_check(trial);
    if (result == SETTINGS_OK) {
        values[key] = (uint16_t)value;
    }
    return result;
}

setting_t settings_find(const char *name)
{
    uint8_t k = 0;
    while (k < SETTING_COUNT && !parse_word_is(name, settings_name((setting_t)k))) {
        k++;
    }
    return (setting_t)k;
}

/* Byte i of the EEPROM image of `v` (everything before the CRC). */
static uint8_t image_byte(const uint16_t *v, uint16_t i)
{
    if (i == 0u) {
        return SETTINGS_VERSION;
    }
    if (i == 1u) {
        return SETTING_COUNT;
    }
    uint16_t word = v[(i - IMAGE_VALUES) / 2u];
    return (uint8_t)(((i - IMAGE_VALUES) & 1u) ? word >> 8 : word);
}

static uint32_t image_crc(const uint16_t *v)
{
    uint32_t crc = CRC32_INIT;
    for (uint16_t i = 0; i < IMAGE_CRC; i++) {
        crc = crc32_update(crc, image_byte(v, i));
    }
    return crc32_final(crc);
}

bool settings_load(void)
{
    uint16_t loaded[SETTING_COUNT];
    for (uint8_t k = 0; k < SETTING_COUNT; k++) {
        uint16_t at = (uint16_t)(IMAGE_VALUES + 2u * k);
        loaded[k] = (uint16_t)(hal_eeprom_read(at) | (uint16_t)hal_eeprom_read(at + 1u) << 8);
    }
    uint32_t stored = 0;
    for (uint8_t b = 0; b < 4u; b++) {
        stored |= (uint32_t)hal_eeprom_read(IMAGE_CRC + b) << (8u * b);
    }
    bool valid = hal_eeprom_read(0) == SETTINGS_VERSION && hal_eeprom_read(1) == SETTING_COUNT &&
                 stored == image_crc(loaded) && values_check(loaded) == SETTINGS_OK;
    for (uint8_t k = 0; k < SETTING_COUNT; k++) {
        values[k] = valid ? loaded[k] : flash_read_u16(&info[k].fallback);
    }
    return valid;
}

void settings_save(void)
{
    for (uint16_t i = 0; i < IMAGE_CRC; i++) {
        hal_eeprom_write(i, image_byte(values, i));
    }
    uint32_t crc = image_crc(values);
    for (uint8_t b = 0; b < 4u; b++) {
        hal_eeprom_write(IMAGE_CRC + b, (uint8_t)(crc >> (8u * b)));
    }
}
