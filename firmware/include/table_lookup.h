/* Apex height -> servo angle through the generated jump table. */
#ifndef TABLE_LOOKUP_H
#define TABLE_LOOKUP_H

#include <stdbool.h>
#include <stdint.h>

/* Angle (0.1 deg) for a target apex (0.1 mm), clamped to the table's ends.
 * Binary search plus one multiply and a shift: no division (docs/CODEGEN.md).
 * codegen/lookup.py is its bit-exact Python twin. */
uint16_t table_lookup(uint16_t target);

/* CRC32 of the table bytes as they sit in flash. */
uint32_t table_crc(void);

/* Computes the CRC once; false when it differs from JUMP_TABLE_CRC32. */
bool table_init(void);

/* The result of table_init(), and the CRC it computed. */
bool table_ok(void);
uint32_t table_crc_at_boot(void);

#endif /* TABLE_LOOKUP_H */
