/* EEPROM access; update (not write) so unchanged bytes cost no wear. */
#include <avr/eeprom.h>

#include "hal.h"

uint8_t hal_eeprom_read(uint16_t addr) { return eeprom_read_byte((const uint8_t *)addr); }

void hal_eeprom_write(uint16_t addr, uint8_t value)
{
    eeprom_update_byte((uint8_t *)addr, value);
}
