/*
 * GENERATED FILE - DO NOT EDIT.
 * Written by `host codegen` (host 0.1.0) from calibration sha256 99e20ee068f3...
 * Table CRC32 336d81a6 over the bytes described in docs/CODEGEN.md.
 */
#include "jump_table.h"

/* The header and this file are written one after the other; a run killed between
 * the two leaves a mixed pair, which must never build (tests/test_kill_write.py). */
#if JUMP_TABLE_CRC32 != 0x336d81a6UL
#error "jump_table.h and jump_table.c are from different host codegen runs: regenerate"
#endif

const uint16_t jump_table_apex[JUMP_TABLE_POINTS] FLASH_ATTR = {
    504u,
    716u,
    984u,
    1128u,
    1271u,
    1334u,
    1402u,
    1406u,
};

const uint16_t jump_table_angle[JUMP_TABLE_POINTS] FLASH_ATTR = {
    199u,
    361u,
    533u,
    645u,
    829u,
    955u,
    1231u,
    1266u,
};

const uint32_t jump_table_slope[JUMP_TABLE_POINTS - 1u] FLASH_ATTR = {
    50079UL,
    42060UL,
    50972UL,
    84326UL,
    131072UL,
    265999UL,
    573440UL,
};
