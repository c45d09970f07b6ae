/*
 * GENERATED FILE - DO NOT EDIT.
 * Written by `host codegen` (host 0.1.0) from calibration sha256 8c8992c1567d...
 * Table CRC32 e4e0ff16 over the bytes described in docs/CODEGEN.md.
 */
#include "jump_table.h"

/* The header and this file are written one after the other; a run killed between
 * the two leaves a mixed pair, which must never build (tests/test_kill_write.py). */
#if JUMP_TABLE_CRC32 != 0xe4e0ff16UL
#error "jump_table.h and jump_table.c are from different host codegen runs: regenerate"
#endif

const uint16_t jump_table_apex[JUMP_TABLE_POINTS] FLASH_ATTR = {
    504u,
    616u,
    785u,
    873u,
    1033u,
    1148u,
    1267u,
    1336u,
    1385u,
    1407u,
};

const uint16_t jump_table_angle[JUMP_TABLE_POINTS] FLASH_ATTR = {
    194u,
    279u,
    395u,
    445u,
    560u,
    664u,
    810u,
    933u,
    1132u,
    1295u,
};

const uint32_t jump_table_slope[JUMP_TABLE_POINTS - 1u] FLASH_ATTR = {
    49737UL,
    44983UL,
    37236UL,
    47104UL,
    59267UL,
    80406UL,
    116825UL,
    266156UL,
    485562UL,
};
