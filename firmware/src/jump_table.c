/*
 * GENERATED FILE - DO NOT EDIT.
 * Written by `host codegen` (host 0.1.0) from calibration sha256 fe3cf47fd21b...
 * Table CRC32 d4fd6602 over the bytes described in docs/CODEGEN.md.
 */
#include "jump_table.h"

/* The header and this file are written one after the other; a run killed between
 * the two leaves a mixed pair, which must never build (tests/test_kill_write.py). */
#if JUMP_TABLE_CRC32 != 0xd4fd6602UL
#error "jump_table.h and jump_table.c are from different host codegen runs: regenerate"
#endif

const uint16_t jump_table_apex[JUMP_TABLE_POINTS] FLASH_ATTR = {
    500u,
    546u,
    755u,
    918u,
    1072u,
    1180u,
    1267u,
    1326u,
    1365u,
    1384u,
};

const uint16_t jump_table_angle[JUMP_TABLE_POINTS] FLASH_ATTR = {
    172u,
    202u,
    331u,
    420u,
    540u,
    655u,
    788u,
    918u,
    1106u,
    1311u,
};

const uint32_t jump_table_slope[JUMP_TABLE_POINTS - 1u] FLASH_ATTR = {
    42741UL,
    40450UL,
    35783UL,
    51067UL,
    69784UL,
    100187UL,
    144401UL,
    315917UL,
    707099UL,
};
