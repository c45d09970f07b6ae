/* The firmware core's entry points, called by each platform's main(). */
#ifndef FW_H
#define FW_H

#define FW_NAME "ipam-sofd"
#define FW_VERSION "0.1.0"

/* Reset every core module to its boot state (safe valve, settings loaded)
 * and print the banner and boot events. Safe to call again: the host
 * simulator resets the core this way. */
void fw_init(void);

/* One main-loop pass: realtime abort, received bytes, sequencer, LED,
 * watchdog. Never blocks except while the UART transmit queue is full. */
void fw_poll(void);

#ifdef FW_TEST_HOOKS
/* HANG: stop the main loop for good at the end of this pass (the watchdog must fire). */
void fw_test_hang_request(void);
#endif

#endif /* FW_H */
