/*
 * Runs a firmware ELF on simavr's ATmega328P with a scripted UART: after
 * --wait-ms of simulated time it types the given line, then keeps running to
 * --run-ms and prints everything the firmware sent. Used by the AVR tests to
 * check paths the host simulator cannot prove on the real code, such as a
 * watchdog reset reported through MCUSR (build the ELF with -DFW_TEST_HOOKS
 * and send "HANG").
 *
 * Build: cc uart_script.c -I/usr/include/simavr -lsimavr -lsimavrparts
 *        -lelf -lpthread -lutil -o uart_script
 * Usage: uart_script ELF WAIT_MS LINE RUN_MS
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <avr_uart.h>
#include <sim_avr.h>
#include <sim_elf.h>
#include <sim_irq.h>

#define F_CPU_HZ 16000000UL

static void on_output(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    (void)param;
    putchar((int)(value & 0xFFu));
}

static avr_cycle_count_t ms_to_cycles(unsigned long ms)
{
    return (avr_cycle_count_t)ms * (F_CPU_HZ / 1000UL);
}

int main(int argc, char **argv)
{
    if (argc != 5) {
        fprintf(stderr, "usage: %s ELF WAIT_MS LINE RUN_MS\n", argv[0]);
        return 2;
    }
    elf_firmware_t firmware = {0};
    if (elf_read_firmware(argv[1], &firmware) != 0) {
        fprintf(stderr, "cannot read %s\n", argv[1]);
        return 2;
    }
    avr_t *avr = avr_make_mcu_by_name("atmega328p");
    if (avr == NULL) {
        return 2;
    }
    avr_init(avr);
    firmware.frequency = F_CPU_HZ;
    avr_load_firmware(avr, &firmware);
    uint32_t flags = 0;
    avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
    flags &= ~(uint32_t)AVR_UART_FLAG_STDIO;
    avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT),
                            on_output, NULL);
    avr_irq_t *input = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
    avr_cycle_count_t typed_at = ms_to_cycles(strtoul(argv[2], NULL, 10));
    avr_cycle_count_t end = ms_to_cycles(strtoul(argv[4], NULL, 10));
    const char *line = argv[3];
    size_t next = 0;
    avr_cycle_count_t byte_time = F_CPU_HZ / 11520UL; /* one 8N1 byte at 115200 */
    int state = cpu_Running;
    while (avr->cycle < end && state != cpu_Done && state != cpu_Crashed) {
        if (avr->cycle >= typed_at + byte_time * next && next <= strlen(line)) {
            avr_raise_irq(input, next < strlen(line) ? (uint8_t)line[next] : '\n');
            next++;
        }
        state = avr_run(avr);
    }
    fflush(stdout);
    return state == cpu_Crashed ? 1 : 0;
}
