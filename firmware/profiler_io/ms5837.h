/* MS5837-30BA (Blue Robotics Bar30) conversion, datasheet's first- and second-order
 * compensation, integer-exact. Plain C99: builds for the AVR and for the host (the test
 * checks the datasheet's example; the HIL harness uses it to answer as the sensor). */
#ifndef PROFILER_MS5837_H
#define PROFILER_MS5837_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define MS5837_ADDR 0x76
#define MS5837_CMD_RESET 0x1E
#define MS5837_CMD_ADC_READ 0x00
#define MS5837_CMD_PROM_READ 0xA0       /* + 2 * word, words 0..6 */
#define MS5837_CMD_CONVERT_D1 0x40      /* + 2 * osr index (0: 256 .. 5: 8192) */
#define MS5837_CMD_CONVERT_D2 0x50
#define MS5837_PROM_WORDS 7

/* The 4-bit CRC of the PROM (word 0's top nibble excluded), datasheet's algorithm. */
uint8_t ms5837_crc4(const uint16_t prom[MS5837_PROM_WORDS]);
/* 1 when the CRC in word 0's top nibble matches the PROM. */
int ms5837_prom_ok(const uint16_t prom[MS5837_PROM_WORDS]);

/* Pressure (0.1 mbar = 10 Pa units, absolute) and temperature (0.01 degC) from the raw
 * conversions D1 and D2. second_order: apply the datasheet's second-order correction.
 * Integer divisions truncate toward zero, as in C (the datasheet's example gives
 * P = 39998 and TEMP = 1982 first-order). */
void ms5837_compensate(const uint16_t prom[MS5837_PROM_WORDS], uint32_t d1, uint32_t d2,
                       int second_order, int32_t *p_decimbar, int32_t *temp_centi_c);

#ifdef __cplusplus
}
#endif

#endif
