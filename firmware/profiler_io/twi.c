/* Polling TWI master: see twi.h. */
#include "twi.h"

#include <avr/io.h>
#include <util/twi.h>

#ifndef F_CPU
#define F_CPU 16000000UL
#endif

/* About 1 ms at 16 MHz: one byte takes 25 us at 400 kHz, 90 us at 100 kHz. */
#define TWI_SPIN_LIMIT 4000u

static uint32_t twi_scl_hz = 400000;

void twi_init(uint32_t scl_hz)
{
    twi_scl_hz = scl_hz;
    TWSR = 0; /* prescaler 1 */
    TWBR = (uint8_t)(((F_CPU / scl_hz) - 16) / 2);
    TWCR = _BV(TWEN);
}

static void twi_reset(void)
{
    TWCR = 0;
    twi_init(twi_scl_hz);
}

static int twi_wait(void)
{
    for (uint16_t i = 0; i < TWI_SPIN_LIMIT; i++)
        if (TWCR & _BV(TWINT))
            return 0;
    return -1;
}

static int twi_start(uint8_t sla)
{
    TWCR = _BV(TWINT) | _BV(TWSTA) | _BV(TWEN);
    if (twi_wait() < 0)
        return -1;
    uint8_t st = TW_STATUS;
    if (st != TW_START && st != TW_REP_START)
        return -1;
    TWDR = sla;
    TWCR = _BV(TWINT) | _BV(TWEN);
    if (twi_wait() < 0)
        return -1;
    st = TW_STATUS;
    return (st == TW_MT_SLA_ACK || st == TW_MR_SLA_ACK) ? 0 : -1;
}

static void twi_stop(void)
{
    TWCR = _BV(TWINT) | _BV(TWSTO) | _BV(TWEN);
    for (uint16_t i = 0; i < TWI_SPIN_LIMIT && (TWCR & _BV(TWSTO)); i++)
        ;
}

int twi_write(uint8_t addr, const uint8_t *data, uint8_t n)
{
    if (twi_start((uint8_t)(addr << 1) | TW_WRITE) < 0)
        goto fail;
    for (uint8_t i = 0; i < n; i++) {
        TWDR = data[i];
        TWCR = _BV(TWINT) | _BV(TWEN);
        if (twi_wait() < 0 || TW_STATUS != TW_MT_DATA_ACK)
            goto fail;
    }
    twi_stop();
    return 0;
fail:
    twi_reset();
    return -1;
}

int twi_read(uint8_t addr, uint8_t *data, uint8_t n)
{
    if (twi_start((uint8_t)(addr << 1) | TW_READ) < 0)
        goto fail;
    for (uint8_t i = 0; i < n; i++) {
        uint8_t last = i + 1 == n;
        TWCR = _BV(TWINT) | _BV(TWEN) | (last ? 0 : _BV(TWEA));
        if (twi_wait() < 0 || TW_STATUS != (last ? TW_MR_DATA_NACK : TW_MR_DATA_ACK))
            goto fail;
        data[i] = TWDR;
    }
    twi_stop();
    return 0;
fail:
    twi_reset();
    return -1;
}
