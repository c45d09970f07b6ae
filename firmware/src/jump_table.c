/*
 * GENERATED FILE - DO NOT EDIT.
 * Written by `host codegen` (host 0.1.0) from calibration sha256 b86ac1e2b7ee...
 * Table CRC32 a3104bf6 over the bytes described in docs/CODEGEN.md.
 */
#include "jump_table.h"

/* The header and this file are written one after the other; a run killed between
 * the two leaves a mixed pair, which must never build (tests/test_kill_write.py). */
#if JUMP_TABLE_CRC32 != 0xa3104bf6UL
#error "jump_table.h and jump_table.c are from different host codegen runs: regenerate"
#endif

const uint16_t jump_table_apex[JUMP_TABLE_POINTS] FLASH_ATTR = {
    500u,
    536u,
    743u,
    943u,
    1066u,
    1182u,
    1289u,
    1341u,
    1383u,
    1384u,
};

const uint16_t jump_table_angle[JUMP_TABLE_POINTS] FLASH_ATTR = {
    194u,
    222u,
    325u,
    439u,
    537u,
    659u,
    828u,
    965u,
    1255u,
    1297u,
};

const uint32_t jump_table_slope[JUMP_TABLE_POINTS - 1u] FLASH_ATTR = {
    50972UL,
    32610UL,
    37356UL,
    52216UL,
    68926UL,
    103510UL,
    172662UL,
    452510UL,
    2752512UL,
};
