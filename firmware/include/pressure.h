/*
 * The supply-pressure sensor: a ratiometric gauge sensor on an ADC channel,
 * described by the pressure_* settings (settings.h). Ratiometric means its
 * output is a fixed fraction of its 5 V supply at a given pressure, and the ADC
 * measures against the same supply (AVcc), so the counts do not depend on the
 * supply's exact voltage: the settings' millivolts are "at 5.000 V".
 */
#ifndef PRESSURE_H
#define PRESSURE_H

#include <stdint.h>

/* ADC full scale: 10-bit conversions, counts 0..1023 span 0..5000 mV. */
#define PRESSURE_ADC_COUNTS 1024u
#define PRESSURE_ADC_MV 5000u

/* Gauge pressure in 0.1 kPa for `sum` = the sum of `n` conversions, by the
 * transfer function in the settings; 0 below the sensor's zero. Integer math:
 * the mean in 0.1 mV (rounded), then the line through (zero_mv, 0) and
 * (full_mv, full_kpa), rounded. host/board/pressure.py is its Python twin. */
uint16_t pressure_from_counts(uint32_t sum, uint8_t n, uint16_t zero_mv, uint16_t full_mv,
                              uint16_t full_kpa);

/* One reading with the current settings: pressure_samples conversions of
 * pressure_pin, averaged. `mean_counts` (may be 0) gets the rounded mean. */
uint16_t pressure_read(uint16_t *mean_counts);

#endif /* PRESSURE_H */
