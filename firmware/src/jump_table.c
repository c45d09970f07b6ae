/*
 * GENERATED FILE - DO NOT EDIT.
 * Written by `host codegen` (host 0.1.0) from calibration sha256 fa8345aac979...
 * Table CRC32 4ab10da3 over the bytes described in docs/CODEGEN.md.
 */
#include "jump_table.h"

/* The header and this file are written one after the other; a run killed between
 * the two leaves a mixed pair, which must never build (tests/test_kill_write.py). */
#if JUMP_TABLE_CRC32 != 0x4ab10da3UL
#error "jump_table.h and jump_table.c are from different host codegen runs: regenerate"
#endif

const uint16_t jump_table_apex[JUMP_TABLE_POINTS] FLASH_ATTR = {
    300u,
    436u,
    607u,
    748u,
    893u,
    1026u,
    1135u,
    1228u,
    1303u,
    1359u,
    1368u,
};

const uint16_t jump_table_angle[JUMP_TABLE_POINTS] FLASH_ATTR = {
    0u,
    52u,
    129u,
    206u,
    304u,
    422u,
    554u,
    717u,
    924u,
    1208u,
    1280u,
};

const uint32_t jump_table_slope[JUMP_TABLE_POINTS - 1u] FLASH_ATTR = {
    25058UL,
    29510UL,
    35789UL,
    44293UL,
    58145UL,
    79365UL,
    114864UL,
    180879UL,
    332361UL,
    524288UL,
};
