/* A small polling I2C (TWI) master for the ATmega328P with a bound on every wait, so a
 * stuck bus can never hang the firmware (the watchdog must keep running). */
#ifndef PROFILER_TWI_H
#define PROFILER_TWI_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

void twi_init(uint32_t scl_hz);
/* Each returns 0 on success, -1 on a NACK, bus error or timeout (then the bus is reset). */
int twi_write(uint8_t addr, const uint8_t *data, uint8_t n);
int twi_read(uint8_t addr, uint8_t *data, uint8_t n);

#ifdef __cplusplus
}
#endif

#endif
