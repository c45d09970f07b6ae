/*
 * GENERATED FILE - DO NOT EDIT.
 * Written by `host codegen` (host 0.1.0) from calibration sha256 99e20ee068f3...
 * (model dynamic, dataset paper-rig, calibrated by host 0.1.0).
 * Regenerate it with `python -m host codegen`.
 * Interpolation error of the table: at most 0.494 mm (docs/CODEGEN.md).
 */
#ifndef JUMP_TABLE_H
#define JUMP_TABLE_H

#include <stdint.h>

#include "hal_flash.h"

/* Apex heights in 0.1 mm, angles in 0.1 deg, slopes in Q16 0.1 deg per 0.1 mm. */
#define JUMP_TABLE_POINTS 8u
#define JUMP_TABLE_SLOPE_SHIFT 16u
#define JUMP_TABLE_CRC32 0x336d81a6UL

/* Stamps: chain of custody and the rig the table is valid for (0.1 units). */
#define JUMP_TABLE_CAL_SHA256 "99e20ee068f3"
#define JUMP_TABLE_MODEL "dynamic"
#define JUMP_TABLE_HOST_VERSION "0.1.0"
#define JUMP_TABLE_MARGIN_TENTHS 160u /* 2 x measured launch sd up to 126.6 deg, the table's top angle */
#define JUMP_TABLE_MIN_OBSTACLE_TENTHS 344u
#define JUMP_TABLE_MAX_OBSTACLE_TENTHS 1246u
#define JUMP_TABLE_SUPPLY_KPA_TENTHS 2500u
#define JUMP_TABLE_PAYLOAD_G_TENTHS 1000u
#define JUMP_TABLE_SERVO_MIN_DEG 0u
#define JUMP_TABLE_SERVO_MAX_DEG 160u

extern const uint16_t jump_table_apex[JUMP_TABLE_POINTS] FLASH_ATTR;
extern const uint16_t jump_table_angle[JUMP_TABLE_POINTS] FLASH_ATTR;
extern const uint32_t jump_table_slope[JUMP_TABLE_POINTS - 1u] FLASH_ATTR;

#endif /* JUMP_TABLE_H */
