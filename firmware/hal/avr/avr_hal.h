/* Set-up functions of the AVR HAL modules, called once from main(). */
#ifndef AVR_HAL_H
#define AVR_HAL_H

void uart_init(void);
void tick_init(void);
void servo_pwm_init(void);

#endif /* AVR_HAL_H */
