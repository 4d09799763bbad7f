/* The serial wire protocol, the firmware's end: see proto.h and docs/protocol.md. */
#include "proto.h"

#include <string.h>

uint16_t proto_crc16(const uint8_t *data, size_t n)
{
    uint16_t crc = 0xFFFF;
    while (n--) {
        crc ^= (uint16_t)(*data++) << 8;
        for (uint8_t i = 0; i < 8; i++)
            crc = (crc & 0x8000) ? (uint16_t)((crc << 1) ^ 0x1021) : (uint16_t)(crc << 1);
    }
    return crc;
}

size_t proto_cobs_encode(const uint8_t *in, size_t n, uint8_t *out)
{
    /* n <= 254: one block at most between zeros, no 0xFF code needed. */
    size_t code_at = 0, o = 1;
    uint8_t code = 1;
    for (size_t i = 0; i < n; i++) {
        if (in[i] == 0) {
            out[code_at] = code;
            code_at = o++;
            code = 1;
        } else {
            out[o++] = in[i];
            code++;
        }
    }
    out[code_at] = code;
    return o;
}

int proto_cobs_decode(const uint8_t *in, size_t n, uint8_t *out)
{
    size_t i = 0, o = 0;
    while (i < n) {
        uint8_t code = in[i];
        if (code == 0 || i + code > n)
            return -1;
        for (uint8_t k = 1; k < code; k++)
            out[o++] = in[i + k];
        i += code;
        if (code != 0xFF && i < n)
            out[o++] = 0;
    }
    return (int)o;
}

/* little-endian field writers and readers */
static uint8_t *put16(uint8_t *p, uint16_t v) { p[0] = (uint8_t)v; p[1] = (uint8_t)(v >> 8); return p + 2; }
static uint8_t *put32(uint8_t *p, uint32_t v) { p = put16(p, (uint16_t)v); return put16(p, (uint16_t)(v >> 16)); }
static uint16_t get16(const uint8_t *p) { return (uint16_t)(p[0] | ((uint16_t)p[1] << 8)); }
static uint32_t get32(const uint8_t *p) { return get16(p) | ((uint32_t)get16(p + 2) << 16); }

static int body_size(uint8_t type)
{
    switch (type) {
    case PROTO_TELEMETRY: return 24;
    case PROTO_INFO: return 13;
    case PROTO_MOTOR: return 3;
    case PROTO_CONFIG: return 10;
    case PROTO_RELEASE: return 1;
    default: return -1;
    }
}

size_t proto_encode(const proto_frame *f, uint8_t *out)
{
    uint8_t payload[PROTO_MAX_PAYLOAD];
    uint8_t *p = payload;
    *p++ = PROTO_VERSION;
    *p++ = f->type;
    *p++ = f->seq;
    switch (f->type) {
    case PROTO_TELEMETRY: {
        const proto_telemetry *t = &f->u.telemetry;
        p = put32(p, t->t_ms);
        p = put32(p, (uint32_t)t->pressure_pa);
        p = put16(p, (uint16_t)t->temperature_centi_c);
        p = put16(p, t->piston_counts);
        p = put16(p, (uint16_t)t->duty_bp);
        p = put16(p, t->status);
        p = put16(p, t->rx_bad);
        p = put16(p, t->rx_ok);
        *p++ = t->ack_seq;
        p = put16(p, t->latency_us);
        *p++ = t->watchdog_trips;
        break;
    }
    case PROTO_INFO: {
        const proto_info *i = &f->u.info;
        p = put16(p, i->firmware_version);
        p = put16(p, i->limit_low_counts);
        p = put16(p, i->limit_high_counts);
        p = put16(p, i->watchdog_ms);
        p = put16(p, (uint16_t)i->failsafe_duty_bp);
        p = put16(p, i->full_travel_ms);
        *p++ = i->reset_cause;
        break;
    }
    case PROTO_MOTOR:
        p = put16(p, (uint16_t)f->u.motor.duty_bp);
        *p++ = f->u.motor.ref_seq;
        break;
    case PROTO_CONFIG: {
        const proto_config *c = &f->u.config;
        p = put16(p, c->limit_low_counts);
        p = put16(p, c->limit_high_counts);
        p = put16(p, c->watchdog_ms);
        p = put16(p, (uint16_t)c->failsafe_duty_bp);
        p = put16(p, c->full_travel_ms);
        break;
    }
    case PROTO_RELEASE:
        *p++ = f->u.release.key;
        break;
    default:
        return 0;
    }
    p = put16(p, proto_crc16(payload, (size_t)(p - payload)));
    size_t n = proto_cobs_encode(payload, (size_t)(p - payload), out);
    out[n++] = 0;
    return n;
}

enum proto_error proto_parse(const uint8_t *payload, size_t n, proto_frame *f)
{
    if (n < PROTO_HEADER + PROTO_CRC)
        return PROTO_ERR_SHORT;
    if (proto_crc16(payload, n - PROTO_CRC) != get16(payload + n - PROTO_CRC))
        return PROTO_ERR_CRC;
    if (payload[0] != PROTO_VERSION)
        return PROTO_ERR_VERSION;
    int size = body_size(payload[1]);
    if (size < 0)
        return PROTO_ERR_TYPE;
    if ((size_t)size != n - PROTO_HEADER - PROTO_CRC)
        return PROTO_ERR_LENGTH;
    const uint8_t *p = payload + PROTO_HEADER;
    f->type = payload[1];
    f->seq = payload[2];
    switch (f->type) {
    case PROTO_TELEMETRY: {
        proto_telemetry *t = &f->u.telemetry;
        t->t_ms = get32(p);
        t->pressure_pa = (int32_t)get32(p + 4);
        t->temperature_centi_c = (int16_t)get16(p + 8);
        t->piston_counts = get16(p + 10);
        t->duty_bp = (int16_t)get16(p + 12);
        t->status = get16(p + 14);
        t->rx_bad = get16(p + 16);
        t->rx_ok = get16(p + 18);
        t->ack_seq = p[20];
        t->latency_us = get16(p + 21);
        t->watchdog_trips = p[23];
        break;
    }
    case PROTO_INFO: {
        proto_info *i = &f->u.info;
        i->firmware_version = get16(p);
        i->limit_low_counts = get16(p + 2);
        i->limit_high_counts = get16(p + 4);
        i->watchdog_ms = get16(p + 6);
        i->failsafe_duty_bp = (int16_t)get16(p + 8);
        i->full_travel_ms = get16(p + 10);
        i->reset_cause = p[12];
        break;
    }
    case PROTO_MOTOR:
        f->u.motor.duty_bp = (int16_t)get16(p);
        f->u.motor.ref_seq = p[2];
        break;
    case PROTO_CONFIG: {
        proto_config *c = &f->u.config;
        c->limit_low_counts = get16(p);
        c->limit_high_counts = get16(p + 2);
        c->watchdog_ms = get16(p + 4);
        c->failsafe_duty_bp = (int16_t)get16(p + 6);
        c->full_travel_ms = get16(p + 8);
        break;
    }
    case PROTO_RELEASE:
        f->u.release.key = p[0];
        break;
    }
    return PROTO_OK;
}

void proto_decoder_init(proto_decoder *d)
{
    memset(d, 0, sizeof *d);
}

int proto_feed(proto_decoder *d, uint8_t b, proto_frame *f)
{
    if (b != 0) {
        if (!d->synced) {
            d->skipped++;
        } else if (!d->overlong) {
            if (d->len >= sizeof d->buf) {
                d->overlong = 1;
                d->len = 0;
            } else {
                d->buf[d->len++] = b;
            }
        }
        return 0;
    }
    /* a delimiter */
    if (!d->synced) {
        d->synced = 1;
        return 0;
    }
    if (d->overlong) {
        d->overlong = 0;
        d->bad++;
        d->last_error = PROTO_ERR_OVERLONG;
        return 0;
    }
    if (d->len == 0)
        return 0; /* back-to-back delimiters: an empty frame is not an error */
    uint8_t payload[PROTO_MAX_FRAME];
    int n = proto_cobs_decode(d->buf, d->len, payload);
    d->len = 0;
    enum proto_error e = n < 0 ? PROTO_ERR_COBS : proto_parse(payload, (size_t)n, f);
    if (e != PROTO_OK) {
        d->bad++;
        d->last_error = e;
        return 0;
    }
    d->good++;
    return 1;
}
