/*
 * Cycle counter for the table lookup: runs lookup_bench.c's ELF on simavr's
 * ATmega328P and prints one line "<cycles> <angle>" per call, where cycles is
 * the CPU cycle count between the start and end marker writes to GPIOR0
 * (the call, the lookup and the return; the marker OUT itself adds 1).
 *
 * Build: cc lookup_cycles.c -I/usr/include/simavr -lsimavr -lsimavrparts
 *        -lelf -lpthread -lutil -o lookup_cycles
 * Usage: lookup_cycles BENCH.elf
 */
#include <stdio.h>
#include <stdlib.h>

#include <sim_avr.h>
#include <sim_elf.h>

#define GPIOR0_ADDR 0x3E
#define GPIOR1_ADDR 0x4A
#define GPIOR2_ADDR 0x4B

static avr_cycle_count_t started;
static unsigned angle_low;

static void on_marker(avr_t *avr, avr_io_addr_t addr, uint8_t value, void *param)
{
    (void)param;
    avr->data[addr] = value;
    if (value == 1u) {
        started = avr->cycle;
    } else if (value == 2u) {
        printf("%llu", (unsigned long long)(avr->cycle - started));
    }
}

static void on_result(avr_t *avr, avr_io_addr_t addr, uint8_t value, void *param)
{
    (void)param;
    avr->data[addr] = value;
    if (addr == GPIOR1_ADDR) {
        angle_low = value;
    } else {
        printf(" %u\n", angle_low | ((unsigned)value << 8));
    }
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: %s BENCH.elf\n", argv[0]);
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
    firmware.frequency = 16000000;
    avr_load_firmware(avr, &firmware);
    avr_register_io_write(avr, GPIOR0_ADDR, on_marker, NULL);
    avr_register_io_write(avr, GPIOR1_ADDR, on_result, NULL);
    avr_register_io_write(avr, GPIOR2_ADDR, on_result, NULL);
    int state = cpu_Running;
    while (state != cpu_Done && state != cpu_Crashed) {
        state = avr_run(avr);
    }
    return state == cpu_Done ? 0 : 1;
}
