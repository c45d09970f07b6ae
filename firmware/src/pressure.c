#include "pressure.h"

#include "hal.h"
#include "settings.h"

uint16_t pressure_from_counts(uint32_t sum, uint8_t n, uint16_t zero_mv, uint16_t full_mv,
                              uint16_t full_kpa)
{
    /* sum <= 64 x 1023, so sum x 50000 < 2^32; the mean in 0.1 mV is <= 49995 */
    uint32_t denominator = (uint32_t)n * PRESSURE_ADC_COUNTS;
    uint32_t mean_dmv = (sum * (PRESSURE_ADC_MV * 10u) + denominator / 2u) / denominator;
    uint32_t zero_dmv = (uint32_t)zero_mv * 10u;
    if (mean_dmv <= zero_dmv || full_mv <= zero_mv) {
        return 0u;
    }
    /* kPa tenths = dmv / 10 / span_mv x full_kpa x 10 = dmv x full_kpa / span_mv;
     * dmv < 50000 and full_kpa <= 2000 keep the product below 2^27 */
    uint32_t span_mv = (uint32_t)(full_mv - zero_mv);
    uint32_t tenths = ((mean_dmv - zero_dmv) * full_kpa + span_mv / 2u) / span_mv;
    return tenths > 0xFFFFu ? 0xFFFFu : (uint16_t)tenths;
}

uint16_t pressure_read(uint16_t *mean_counts)
{
    uint8_t channel = (uint8_t)settings_get(SETTING_PRESSURE_PIN);
    uint8_t n = (uint8_t)settings_get(SETTING_PRESSURE_SAMPLES);
    uint32_t sum = 0;
    for (uint8_t i = 0; i < n; i++) {
        sum += hal_adc_read(channel) & 0x3FFu;
    }
    if (mean_counts != 0) {
        *mean_counts = (uint16_t)((sum + n / 2u) / n);
    }
    return pressure_from_counts(sum, n, settings_get(SETTING_PRESSURE_ZERO_MV),
                                settings_get(SETTING_PRESSURE_FULL_MV),
                                settings_get(SETTING_PRESSURE_FULL_KPA));
}
