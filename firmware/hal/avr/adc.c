/* ADC: single conversions against AVcc (REFS0), clock F_CPU/128 = 125 kHz at
 * 16 MHz (within the 50-200 kHz the datasheet asks for 10-bit accuracy): one
 * conversion takes 13 ADC clocks, 104 us. */
#include <avr/io.h>

#include "hal.h"

uint16_t hal_adc_read(uint8_t channel)
{
    ADMUX = (uint8_t)(_BV(REFS0) | (channel & 0x07u));
    ADCSRA = (uint8_t)(_BV(ADEN) | _BV(ADSC) | _BV(ADPS2) | _BV(ADPS1) | _BV(ADPS0));
    while (ADCSRA & _BV(ADSC)) {
    }
    return ADC;
}
