/* The firmware's framing (proto.c) and MS5837 conversion (ms5837.c), compiled for the host
 * and checked against the golden vectors the Python end is tested with (wire_vectors.txt)
 * and the MS5837-30BA datasheet's example.
 *
 *     make -C firmware test
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ms5837.h"
#include "proto.h"

static int failures, checks;

#define CHECK(cond, ...)                                  \
    do {                                                  \
        checks++;                                         \
        if (!(cond)) {                                    \
            failures++;                                   \
            fprintf(stderr, "FAIL line %d: ", lineno);    \
            fprintf(stderr, __VA_ARGS__);                 \
            fputc('\n', stderr);                          \
        }                                                 \
    } while (0)

static int lineno;

static size_t unhex(const char *s, uint8_t *out, size_t cap)
{
    if (strcmp(s, "-") == 0)
        return 0;
    size_t n = strlen(s) / 2;
    if (n > cap) {
        fprintf(stderr, "line %d: hex string too long\n", lineno);
        exit(2);
    }
    for (size_t i = 0; i < n; i++) {
        unsigned v;
        sscanf(s + 2 * i, "%2x", &v);
        out[i] = (uint8_t)v;
    }
    return n;
}

static void hexdump(const char *what, const uint8_t *b, size_t n)
{
    fprintf(stderr, "  %s ", what);
    for (size_t i = 0; i < n; i++)
        fprintf(stderr, "%02x", b[i]);
    fputc('\n', stderr);
}

static const char *error_name(enum proto_error e)
{
    static const char *names[] = {"ok", "cobs", "short", "crc", "version", "type", "length", "overlong"};
    return names[e];
}

static long num(char **save)
{
    char *t = strtok_r(NULL, " \t\n", save);
    if (!t) {
        fprintf(stderr, "line %d: missing field\n", lineno);
        exit(2);
    }
    return strtol(t, NULL, 10);
}

static void check_frame(char *type, char **save)
{
    proto_frame f;
    memset(&f, 0, sizeof f);
    f.seq = (uint8_t)num(save);
    if (strcmp(type, "telemetry") == 0) {
        proto_telemetry *t = &f.u.telemetry;
        f.type = PROTO_TELEMETRY;
        t->t_ms = (uint32_t)strtoul(strtok_r(NULL, " \t\n", save), NULL, 10);
        t->pressure_pa = (int32_t)num(save);
        t->temperature_centi_c = (int16_t)num(save);
        t->piston_counts = (uint16_t)num(save);
        t->duty_bp = (int16_t)num(save);
        t->status = (uint16_t)num(save);
        t->rx_bad = (uint16_t)num(save);
        t->rx_ok = (uint16_t)num(save);
        t->ack_seq = (uint8_t)num(save);
        t->latency_us = (uint16_t)num(save);
        t->watchdog_trips = (uint8_t)num(save);
    } else if (strcmp(type, "info") == 0) {
        proto_info *i = &f.u.info;
        f.type = PROTO_INFO;
        i->firmware_version = (uint16_t)num(save);
        i->limit_low_counts = (uint16_t)num(save);
        i->limit_high_counts = (uint16_t)num(save);
        i->watchdog_ms = (uint16_t)num(save);
        i->failsafe_duty_bp = (int16_t)num(save);
        i->full_travel_ms = (uint16_t)num(save);
        i->reset_cause = (uint8_t)num(save);
    } else if (strcmp(type, "motor") == 0) {
        f.type = PROTO_MOTOR;
        f.u.motor.duty_bp = (int16_t)num(save);
        f.u.motor.ref_seq = (uint8_t)num(save);
    } else if (strcmp(type, "config") == 0) {
        proto_config *c = &f.u.config;
        f.type = PROTO_CONFIG;
        c->limit_low_counts = (uint16_t)num(save);
        c->limit_high_counts = (uint16_t)num(save);
        c->watchdog_ms = (uint16_t)num(save);
        c->failsafe_duty_bp = (int16_t)num(save);
        c->full_travel_ms = (uint16_t)num(save);
    } else if (strcmp(type, "release") == 0) {
        f.type = PROTO_RELEASE;
        f.u.release.key = (uint8_t)num(save);
    } else {
        fprintf(stderr, "line %d: unknown frame type %s\n", lineno, type);
        exit(2);
    }
    uint8_t want[PROTO_MAX_FRAME + 8], got[PROTO_MAX_FRAME];
    size_t nwant = unhex(strtok_r(NULL, " \t\n", save), want, sizeof want);
    size_t ngot = proto_encode(&f, got);
    CHECK(ngot == nwant && memcmp(got, want, ngot) == 0, "encode %s", type);
    if (ngot != nwant || memcmp(got, want, ngot) != 0) {
        hexdump("want", want, nwant);
        hexdump("got ", got, ngot);
    }
    /* and back: the golden bytes through the incremental decoder give the same frame */
    proto_decoder d;
    proto_decoder_init(&d);
    d.synced = 1;
    proto_frame back;
    int complete = 0;
    for (size_t i = 0; i < nwant; i++)
        complete += proto_feed(&d, want[i], &back);
    CHECK(complete == 1 && back.type == f.type && back.seq == f.seq, "decode %s", type);
    uint8_t again[PROTO_MAX_FRAME];
    size_t nagain = complete ? proto_encode(&back, again) : 0;
    CHECK(nagain == nwant && memcmp(again, want, nwant) == 0, "decode %s: fields differ", type);
}

static void check_ms5837(void)
{
    /* MS5837-30BA datasheet, example: C1..C6, D1, D2 -> P 3999.8 mbar, TEMP 19.8x degC */
    uint16_t prom[MS5837_PROM_WORDS] = {0, 34982, 36352, 20328, 22354, 26646, 26146};
    int32_t p, t;
    lineno = 0;
    ms5837_compensate(prom, 4958179, 6815414, 0, &p, &t);
    CHECK(p == 39998, "ms5837 first-order P = %ld, expected 39998", (long)p);
    CHECK(t == 1982, "ms5837 first-order TEMP = %ld, expected 1982 (C truncation)", (long)t);
    ms5837_compensate(prom, 4958179, 6815414, 1, &p, &t);
    /* below 20 degC: Ti = 3 dT^2 / 2^33 = 0, OFFi = 3 (18)^2 / 2, SENSi = 5 (18)^2 / 8 */
    CHECK(p == 39998 || p == 39997, "ms5837 second-order P = %ld", (long)p);
    CHECK(t == 1982, "ms5837 second-order TEMP = %ld", (long)t);
    /* the PROM CRC: word 0 carries it in its top nibble */
    uint16_t good[MS5837_PROM_WORDS] = {0x0034, 34982, 36352, 20328, 22354, 26646, 26146};
    good[0] = (uint16_t)(good[0] | (ms5837_crc4(good) << 12));
    CHECK(ms5837_prom_ok(good), "ms5837 PROM CRC round trip");
    good[3] ^= 0x0100;
    CHECK(!ms5837_prom_ok(good), "ms5837 PROM CRC catches a flipped bit");
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: %s wire_vectors.txt\n", argv[0]);
        return 2;
    }
    FILE *fp = fopen(argv[1], "r");
    if (!fp) {
        perror(argv[1]);
        return 2;
    }
    static char line[8192];
    while (fgets(line, sizeof line, fp)) {
        lineno++;
        char *save;
        char *kind = strtok_r(line, " \t\n", &save);
        if (!kind || kind[0] == '#')
            continue;
        static uint8_t a[1024], b[1024], c[1024];
        if (strcmp(kind, "crc") == 0) {
            size_t n = unhex(strtok_r(NULL, " \t\n", &save), a, sizeof a);
            unsigned want = (unsigned)strtoul(strtok_r(NULL, " \t\n", &save), NULL, 16);
            unsigned got = proto_crc16(a, n);
            CHECK(got == want, "crc %04x, expected %04x", got, want);
        } else if (strcmp(kind, "cobs") == 0) {
            size_t n = unhex(strtok_r(NULL, " \t\n", &save), a, sizeof a);
            size_t m = unhex(strtok_r(NULL, " \t\n", &save), b, sizeof b);
            size_t e = proto_cobs_encode(a, n, c);
            CHECK(e == m && memcmp(b, c, m) == 0, "cobs encode");
            int d = proto_cobs_decode(b, m, c);
            CHECK(d == (int)n && memcmp(a, c, n) == 0, "cobs decode");
        } else if (strcmp(kind, "frame") == 0) {
            check_frame(strtok_r(NULL, " \t\n", &save), &save);
        } else if (strcmp(kind, "stream") == 0) {
            size_t n = unhex(strtok_r(NULL, " \t\n", &save), a, sizeof a);
            long good = num(&save), bad = num(&save), skipped = num(&save);
            const char *last = strtok_r(NULL, " \t\n", &save);
            proto_decoder d;
            proto_decoder_init(&d);
            proto_frame f;
            long complete = 0;
            for (size_t i = 0; i < n; i++)
                complete += proto_feed(&d, a[i], &f);
            CHECK(complete == good && d.good == good, "stream good %ld, expected %ld", complete, good);
            CHECK(d.bad == bad, "stream bad %u, expected %ld", d.bad, bad);
            CHECK(d.skipped == skipped, "stream skipped %u, expected %ld", d.skipped, skipped);
            CHECK(strcmp(error_name(d.last_error), last) == 0, "stream last error %s, expected %s",
                  error_name(d.last_error), last);
        } else {
            fprintf(stderr, "line %d: unknown vector kind %s\n", lineno, kind);
            return 2;
        }
    }
    fclose(fp);
    check_ms5837();
    printf("%d checks, %d failures\n", checks, failures);
    return failures ? 1 : 0;
}
