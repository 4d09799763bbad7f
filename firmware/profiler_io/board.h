/* Pins, timing and the defaults the firmware runs with until the host configures it.
 * The defaults are the nominal calibration of docs/protocol.md: the FESTO transmitter's
 * ADC counts = 512 + 16.4 per mm, so the +-25 mm travel is counts 102..922. */
#ifndef PROFILER_BOARD_H
#define PROFILER_BOARD_H

#define FIRMWARE_VERSION 0x0100u       /* 1.0 */
#define SERIAL_BAUD 115200UL

#define PIN_PWM 9                      /* OC1A: motor driver PWM input */
#define PIN_DIR 7                      /* motor driver direction: HIGH = piston out (PD7; not pin 8,
                                        * ICP1, which simavr lets clobber ICR1 = TOP) */
#define PIN_POSITION A0                /* piston position transmitter, 0..5 V */
#define PIN_RELEASE 4                  /* drop weight: HIGH drives the burn wire (or the release) */
#define RELEASE_BURN_MS 10000UL        /* how long the burn wire is driven */

#define PWM_TOP 400u                   /* Timer1 phase-correct, ICR1 = 400: 20 kHz */
#define SLOT_US 10000UL                /* pressure D1/D2 alternate every 10 ms slot */
#define TELEMETRY_SLOTS 2              /* telemetry every 2 slots: 20 ms, 50 Hz */
#define INFO_EVERY_FRAMES 50           /* an INFO frame once a second */

#define DEFAULT_LIMIT_LOW_COUNTS 102u
#define DEFAULT_LIMIT_HIGH_COUNTS 922u
#define DEFAULT_WATCHDOG_MS 500u       /* docs/protocol.md: no valid command for 0.5 s */
#define DEFAULT_FAILSAFE_DUTY_BP 10000 /* full speed out: full buoyancy */
#define DEFAULT_FULL_TRAVEL_MS 12000u  /* 50 mm at 6.2 mm/s is 8 s; with margin */

#define WATCHDOG_MS_MIN 100u
#define WATCHDOG_MS_MAX 10000u

#define PISTON_VALID_MIN_COUNTS 20u    /* outside: open or shorted transmitter */
#define PISTON_VALID_MAX_COUNTS 1003u

#define MS5837_OSR_INDEX 4             /* OSR 4096: 9.04 ms max conversion, in a 10 ms slot */
#define SENSOR_RETRY_MS 1000UL         /* re-initialise a failed pressure sensor this often */

#endif
