/* Apex height -> servo angle through the generated jump table. */
#ifndef TABLE_LOOKUP_H
#define TABLE_LOOKUP_H

#include <stdbool.h>
#include <stdint.h>

/* Angle (0.1 deg) for a target apex (0.1 mm), clamped to the table's ends.
 * Binary search plus one multiply and a shift: no division (docs/CODEGEN.md).
 * codegen/lookup.py is its bit-exact Python twin. On a 2-D table: its first
 * row (the lowest tabled pressure). */
uint16_t table_lookup(uint16_t target);

/* CRC32 of the table bytes as they sit in flash. */
uint32_t table_crc(void);

/* Computes the CRC once; false when it differs from JUMP_TABLE_CRC32. */
bool table_init(void);

/* The result of table_init(), and the CRC it computed. */
bool table_ok(void);
uint32_t table_crc_at_boot(void);

/* A 2-D table (obstacle x supply pressure, docs/CODEGEN.md "2-D table"): one row
 * of apex -> angle points per tabled pressure. Between two rows everything is
 * interpolated linearly in pressure with a Q15 fraction computed without a
 * division (a Q24 reciprocal of the row spacing per gap). Defined only when
 * jump_table.h says JUMP_TABLE_PRESSURES. */
#define TABLE_FRAC_SHIFT 15u
#define TABLE_FRAC_ONE (1u << TABLE_FRAC_SHIFT)
#define TABLE_FRAC_HALF (1UL << (TABLE_FRAC_SHIFT - 1u))
#define TABLE_INV_SHIFT 24u
#define TABLE_PLACE_SHIFT 16u
#define TABLE_PLACE_ONE (1UL << TABLE_PLACE_SHIFT)
#define TABLE_PLACE_HALF (1UL << (TABLE_PLACE_SHIFT - 1u))

typedef struct {
    uint8_t row;   /* the lower of the two rows the pressure lies between */
    uint16_t frac; /* Q15 distance from it towards the next row (0..32768) */
} table_at_t;

/* Where `kpa_tenths` lies between the rows; false below the lowest row (a jump
 * there is refused). At or above the highest row: that row (frac = one). */
bool table_at_pressure(uint16_t kpa_tenths, table_at_t *at);

/* a + (b - a) x frac, rounded half away from a; exact at frac 0 and one. */
uint16_t table_lerp(uint16_t a, uint16_t b, uint16_t frac);

/* The margin and the clearable obstacle range at a pressure (0.1 mm). */
uint16_t table_margin_at(const table_at_t *at);
uint16_t table_min_obstacle_at(const table_at_t *at);
uint16_t table_max_obstacle_at(const table_at_t *at);

/* Angle (0.1 deg) for a target apex at a pressure. The rows' apex ranges are
 * interpolated to the pressure; the target's place in that range (Q16, one
 * division) is carried to each row's own range, each row's 1-D lookup answers
 * there, and the two angles are interpolated in pressure. At a row's pressure
 * the place maps back to the target itself, so the lookup is that row's 1-D
 * lookup: exact at every grid point. The place, not the apex, is what two
 * rows agree on: at the same fraction of its range a wider gate is needed at
 * every pressure (docs/CODEGEN.md, "2-D table"). */
uint16_t table_lookup_at(const table_at_t *at, uint16_t target);

#endif /* TABLE_LOOKUP_H */
