/* MS5837-30BA conversion: see ms5837.h. */
#include "ms5837.h"

uint8_t ms5837_crc4(const uint16_t prom[MS5837_PROM_WORDS])
{
    uint16_t rem = 0;
    for (uint8_t i = 0; i < 16; i++) {
        /* 8 words, big-endian bytes; word 0 without its CRC nibble, word 7 is zero */
        uint8_t w = (uint8_t)(i >> 1);
        uint16_t word = w == 0 ? (uint16_t)(prom[0] & 0x0FFF) : (w < MS5837_PROM_WORDS ? prom[w] : 0);
        rem ^= (i & 1) ? (uint16_t)(word & 0x00FF) : (uint16_t)(word >> 8);
        for (uint8_t bit = 0; bit < 8; bit++)
            rem = (rem & 0x8000) ? (uint16_t)((rem << 1) ^ 0x3000) : (uint16_t)(rem << 1);
    }
    return (uint8_t)((rem >> 12) & 0x0F);
}

int ms5837_prom_ok(const uint16_t prom[MS5837_PROM_WORDS])
{
    return ms5837_crc4(prom) == (prom[0] >> 12);
}

void ms5837_compensate(const uint16_t prom[MS5837_PROM_WORDS], uint32_t d1, uint32_t d2,
                       int second_order, int32_t *p_decimbar, int32_t *temp_centi_c)
{
    int32_t dt = (int32_t)d2 - (int32_t)((uint32_t)prom[5] * 256u);
    int64_t sens = (int64_t)prom[1] * 32768 + ((int64_t)prom[3] * dt) / 256;
    int64_t off = (int64_t)prom[2] * 65536 + ((int64_t)prom[4] * dt) / 128;
    int32_t temp = (int32_t)(2000 + ((int64_t)dt * prom[6]) / 8388608);
    if (second_order) {
        int64_t ti, offi, sensi;
        int64_t t20 = (int64_t)temp - 2000;
        if (temp / 100 < 20) {
            ti = (3 * (int64_t)dt * dt) / 8589934592LL;
            offi = (3 * t20 * t20) / 2;
            sensi = (5 * t20 * t20) / 8;
            if (temp / 100 < -15) {
                int64_t t15 = (int64_t)temp + 1500;
                offi += 7 * t15 * t15;
                sensi += 4 * t15 * t15;
            }
        } else {
            ti = (2 * (int64_t)dt * dt) / 137438953472LL;
            offi = (t20 * t20) / 16;
            sensi = 0;
        }
        off -= offi;
        sens -= sensi;
        temp -= (int32_t)ti;
    }
    *p_decimbar = (int32_t)((((int64_t)d1 * sens) / 2097152 - off) / 8192);
    *temp_centi_c = temp;
}
