/*
 * GENERATED FILE - DO NOT EDIT.
 * Written by `host codegen` (host 0.1.0) from calibration sha256 31ce3de071e4...
 * Table CRC32 5863c409 over the bytes described in docs/CODEGEN.md.
 */
#include "jump_table.h"

/* The header and this file are written one after the other; a run killed between
 * the two leaves a mixed pair, which must never build (tests/test_kill_write.py). */
#if JUMP_TABLE_CRC32 != 0x5863c409UL
#error "jump_table.h and jump_table.c are from different host codegen runs: regenerate"
#endif

const uint16_t jump_table_apex[JUMP_TABLE_POINTS] FLASH_ATTR = {
    512u,
    708u,
    996u,
    1133u,
    1273u,
    1335u,
    1404u,
    1407u,
};

const uint16_t jump_table_angle[JUMP_TABLE_POINTS] FLASH_ATTR = {
    197u,
    347u,
    535u,
    643u,
    829u,
    957u,
    1240u,
    1276u,
};

const uint32_t jump_table_slope[JUMP_TABLE_POINTS - 1u] FLASH_ATTR = {
    50155UL,
    42780UL,
    51663UL,
    87069UL,
    135300UL,
    268793UL,
    786432UL,
};
