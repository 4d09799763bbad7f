/* The serial wire protocol (docs/protocol.md), the firmware's end. Plain C99, no Arduino,
 * no I/O: it builds for the AVR and for the host, where firmware/test/test_proto.c checks it
 * against the golden vectors that the Python end (hal/wire.py) is tested with too.
 *
 * Frame on the wire: COBS(payload) 0x00, payload = version type seq body crc16(LE),
 * CRC-16/CCITT-FALSE over version..body, every field little-endian.
 */
#ifndef PROFILER_PROTO_H
#define PROFILER_PROTO_H

#include <stdint.h>
#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

#define PROTO_VERSION 1
#define PROTO_MAX_PAYLOAD 64            /* header + body + crc */
#define PROTO_MAX_FRAME (PROTO_MAX_PAYLOAD + 2)  /* + COBS code + delimiter */
#define PROTO_HEADER 3
#define PROTO_CRC 2
#define PROTO_DUTY_FULL_SCALE 10000      /* duty_bp: basis points, +-10000 = +-100 % */

enum proto_type {
    PROTO_TELEMETRY = 0x01,
    PROTO_INFO = 0x02,
    PROTO_MOTOR = 0x10,
    PROTO_CONFIG = 0x11,
    PROTO_RELEASE = 0x12,
};

#define PROTO_RELEASE_KEY 0xA5u          /* a RELEASE must carry this: no accidental release */

enum proto_status {
    ST_CONFIGURED = 1u << 0,
    ST_FAILSAFE = 1u << 1,
    ST_LIMIT_LOW = 1u << 2,
    ST_LIMIT_HIGH = 1u << 3,
    ST_PRESSURE_FAULT = 1u << 4,
    ST_PISTON_FAULT = 1u << 5,
    ST_CONFIG_REJECTED = 1u << 6,
    ST_RELEASED = 1u << 7,
};

/* Why a frame was rejected (the Python decoder's reasons, same names). */
enum proto_error {
    PROTO_OK = 0,
    PROTO_ERR_COBS,
    PROTO_ERR_SHORT,
    PROTO_ERR_CRC,
    PROTO_ERR_VERSION,
    PROTO_ERR_TYPE,
    PROTO_ERR_LENGTH,
    PROTO_ERR_OVERLONG,
};

typedef struct {
    uint32_t t_ms;
    int32_t pressure_pa;
    int16_t temperature_centi_c;
    uint16_t piston_counts;
    int16_t duty_bp;
    uint16_t status;
    uint16_t rx_bad;
    uint16_t rx_ok;
    uint8_t ack_seq;
    uint16_t latency_us;
    uint8_t watchdog_trips;
} proto_telemetry;

typedef struct {
    uint16_t firmware_version;
    uint16_t limit_low_counts;
    uint16_t limit_high_counts;
    uint16_t watchdog_ms;
    int16_t failsafe_duty_bp;
    uint16_t full_travel_ms;
    uint8_t reset_cause;
} proto_info;

typedef struct {
    int16_t duty_bp;
    uint8_t ref_seq;
} proto_motor;

typedef struct {
    uint16_t limit_low_counts;
    uint16_t limit_high_counts;
    uint16_t watchdog_ms;
    int16_t failsafe_duty_bp;
    uint16_t full_travel_ms;
} proto_config;

typedef struct {
    uint8_t key;            /* PROTO_RELEASE_KEY, else the frame is ignored */
} proto_release;

typedef struct {
    uint8_t type;
    uint8_t seq;
    union {
        proto_telemetry telemetry;
        proto_info info;
        proto_motor motor;
        proto_config config;
        proto_release release;
    } u;
} proto_frame;

uint16_t proto_crc16(const uint8_t *data, size_t n);

/* COBS-encode n bytes (n <= 254) into out (room for n + 1); returns the encoded length. */
size_t proto_cobs_encode(const uint8_t *in, size_t n, uint8_t *out);
/* Decode in place-safe: out may not alias in. Returns the decoded length, or -1. */
int proto_cobs_decode(const uint8_t *in, size_t n, uint8_t *out);

/* Encode a frame into out (PROTO_MAX_FRAME bytes): COBS and the trailing delimiter.
 * Returns the number of bytes to send, 0 for an unknown type. */
size_t proto_encode(const proto_frame *f, uint8_t *out);

/* Parse an unstuffed payload; returns PROTO_OK or why not. */
enum proto_error proto_parse(const uint8_t *payload, size_t n, proto_frame *f);

/* Incremental decoder, fed one byte at a time. */
typedef struct {
    uint8_t buf[PROTO_MAX_FRAME];
    uint8_t len;
    uint8_t synced;     /* bytes before the first delimiter are skipped, not bad */
    uint8_t overlong;
    uint16_t good;
    uint16_t bad;
    uint16_t skipped;
    enum proto_error last_error;
} proto_decoder;

void proto_decoder_init(proto_decoder *d);
/* Returns 1 when b completed a valid frame (written to f), 0 otherwise (bad frames are
 * counted in d->bad, with the reason in d->last_error). */
int proto_feed(proto_decoder *d, uint8_t b, proto_frame *f);

#ifdef __cplusplus
}
#endif

#endif
