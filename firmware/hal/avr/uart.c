/*
 * USART0 at 115200 8N1, interrupt-driven both ways. The receive interrupt
 * takes the realtime abort byte (0x18) itself: it raises a flag the main loop
 * acts on within one pass and never enters the queue, so a full queue or a
 * long line can not delay an abort.
 */
#include <avr/interrupt.h>
#include <avr/io.h>
#include <util/atomic.h>

#include "avr_hal.h"
#include "hal.h"

#define BAUD_DIVISOR ((F_CPU / 8UL / 115200UL) - 1UL) /* U2X: 16 -> 2.1 % error */
#define RX_SIZE 64u
#define TX_SIZE 128u
#define REALTIME_ABORT 0x18u

static volatile uint8_t rx_queue[RX_SIZE];
static volatile uint8_t rx_head;
static volatile uint8_t rx_tail;
static volatile uint8_t tx_queue[TX_SIZE];
static volatile uint8_t tx_head;
static volatile uint8_t tx_tail;
static volatile bool abort_raised;

void uart_init(void)
{
    UBRR0 = (uint16_t)BAUD_DIVISOR;
    UCSR0A = _BV(U2X0);
    UCSR0C = _BV(UCSZ01) | _BV(UCSZ00);
    UCSR0B = _BV(RXEN0) | _BV(TXEN0) | _BV(RXCIE0);
}

ISR(USART_RX_vect)
{
    uint8_t byte = UDR0;
    if (byte == REALTIME_ABORT) {
        abort_raised = true;
        return;
    }
    uint8_t next = (uint8_t)((rx_head + 1u) % RX_SIZE);
    if (next != rx_tail) { /* full: the byte is lost, the line will be garbled */
        rx_queue[rx_head] = byte;
        rx_head = next;
    }
}

ISR(USART_UDRE_vect)
{
    if (tx_head == tx_tail) {
        UCSR0B &= (uint8_t)~_BV(UDRIE0);
        return;
    }
    UDR0 = tx_queue[tx_tail];
    tx_tail = (uint8_t)((tx_tail + 1u) % TX_SIZE);
}

void hal_uart_write(uint8_t byte)
{
    uint8_t next = (uint8_t)((tx_head + 1u) % TX_SIZE);
    while (next == tx_tail) {
        /* the transmit interrupt is draining the queue */
    }
    tx_queue[tx_head] = byte;
    tx_head = next;
    UCSR0B |= _BV(UDRIE0);
}

int16_t hal_uart_read(void)
{
    if (rx_head == rx_tail) {
        return -1;
    }
    uint8_t byte = rx_queue[rx_tail];
    rx_tail = (uint8_t)((rx_tail + 1u) % RX_SIZE);
    return byte;
}

bool hal_abort_take(void)
{
    bool raised;
    ATOMIC_BLOCK(ATOMIC_RESTORESTATE)
    {
        raised = abort_raised;
        abort_raised = false;
    }
    return raised;
}
