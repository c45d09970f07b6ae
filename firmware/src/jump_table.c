/*
 * GENERATED FILE - DO NOT EDIT.
 * Written by `host codegen` (host 0.1.0) from calibration sha256 80b65083444f...
 * Table CRC32 c16422a3 over the bytes described in docs/CODEGEN.md.
 */
#include "jump_table.h"

/* The header and this file are written one after the other; a run killed between
 * the two leaves a mixed pair, which must never build (tests/test_kill_write.py). */
#if JUMP_TABLE_CRC32 != 0xc16422a3UL
#error "jump_table.h and jump_table.c are from different host codegen runs: regenerate"
#endif

const uint16_t jump_table_apex[JUMP_TABLE_POINTS] FLASH_ATTR = {
    502u,
    553u,
    733u,
    935u,
    1067u,
    1181u,
    1286u,
    1340u,
    1384u,
    1385u,
};

const uint16_t jump_table_angle[JUMP_TABLE_POINTS] FLASH_ATTR = {
    201u,
    240u,
    332u,
    441u,
    539u,
    651u,
    819u,
    956u,
    1244u,
    1260u,
};

const uint32_t jump_table_slope[JUMP_TABLE_POINTS - 1u] FLASH_ATTR = {
    50116UL,
    33496UL,
    35363UL,
    48656UL,
    64386UL,
    104858UL,
    166267UL,
    428963UL,
    1048576UL,
};
