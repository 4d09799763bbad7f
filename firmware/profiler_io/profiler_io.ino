/* Profiler I/O board firmware for the Arduino Uno (ATmega328P, 16 MHz).
 *
 * Reads the Bar30 (MS5837-30BA) on I2C and the piston position transmitter on A0, drives the
 * motor driver by PWM (pin 9, Timer1 at 20 kHz) and direction (pin 7), streams a TELEMETRY
 * frame every 20 ms and applies MOTOR commands within the travel limits. Its own watchdog:
 * no valid MOTOR for watchdog_ms (0.5 s) and it drives the piston out to full buoyancy by
 * itself (status FAILSAFE) until the host commands again. The AVR's hardware watchdog resets
 * the board if the loop ever hangs. Protocol: docs/protocol.md.
 */
#include <Arduino.h>
#include <Wire.h>
#include <avr/io.h>
#include <avr/wdt.h>

#include "board.h"
#include "ms5837.h"
#include "proto.h"

/* The reset cause, saved before anything clears it (avr-libc's .init3 idiom). */
uint8_t reset_cause_mirror __attribute__((section(".noinit")));
void save_reset_cause(void) __attribute__((naked)) __attribute__((used)) __attribute__((section(".init3")));
void save_reset_cause(void)
{
    reset_cause_mirror = MCUSR;
    MCUSR = 0;
    wdt_disable();
}

static proto_decoder rx;
static proto_config cfg;
static uint8_t tx_seq;
static uint8_t configured, config_rejected, info_due;
static uint16_t rx_ok, rx_wrong_type;
static uint8_t ack_seq;
static uint16_t latency_us = 0xFFFF;

/* the last telemetry frames sent, to measure the command latency */
static struct { uint8_t seq; uint8_t valid; uint32_t t_us; } sent[8];

static int16_t cmd_duty_bp;
static int16_t applied_duty_bp;
static uint32_t last_motor_ms;
static uint8_t failsafe, watchdog_trips;
static uint32_t failsafe_since_ms;
static uint8_t released;
static uint32_t released_since_ms;

static uint16_t prom[MS5837_PROM_WORDS];
static uint8_t sensor_ok, have_d1, have_d2;
static uint32_t d1, d2, sensor_retry_ms;
static enum { CONV_NONE, CONV_D1, CONV_D2 } pending;

static uint16_t piston_counts;
static uint32_t slot, next_slot_us, frames_sent;

/* I2C through the Arduino Wire library, with its timeout so that a stuck bus cannot hang
 * the loop (and with it the watchdog). */
static int sensor_command(uint8_t cmd)
{
    Wire.beginTransmission((uint8_t)MS5837_ADDR);
    Wire.write(cmd);
    return Wire.endTransmission() == 0 ? 0 : -1;
}

static int sensor_read(uint8_t *b, uint8_t n)
{
    if (Wire.requestFrom((uint8_t)MS5837_ADDR, n) != n)
        return -1;
    for (uint8_t i = 0; i < n; i++)
        b[i] = (uint8_t)Wire.read();
    return 0;
}

static void sensor_init(void)
{
    sensor_ok = 0;
    have_d1 = have_d2 = 0;
    pending = CONV_NONE;
    if (sensor_command(MS5837_CMD_RESET) < 0)
        return;
    delay(10); /* reset takes 2.8 ms */
    for (uint8_t i = 0; i < MS5837_PROM_WORDS; i++) {
        uint8_t b[2];
        if (sensor_command((uint8_t)(MS5837_CMD_PROM_READ + 2 * i)) < 0 || sensor_read(b, 2) < 0)
            return;
        prom[i] = (uint16_t)((b[0] << 8) | b[1]);
    }
    sensor_ok = ms5837_prom_ok(prom);
}

/* Read the conversion started in the previous slot and start the next one. */
static void sensor_slot(uint8_t want_d1)
{
    if (!sensor_ok) {
        if (millis() - sensor_retry_ms >= SENSOR_RETRY_MS) {
            sensor_retry_ms = millis();
            sensor_init();
        }
        if (!sensor_ok)
            return;
    }
    if (pending != CONV_NONE) {
        uint8_t b[3];
        if (sensor_command(MS5837_CMD_ADC_READ) < 0 || sensor_read(b, 3) < 0) {
            sensor_ok = 0;
            sensor_retry_ms = millis();
            return;
        }
        uint32_t v = ((uint32_t)b[0] << 16) | ((uint32_t)b[1] << 8) | b[2];
        if (pending == CONV_D1) { d1 = v; have_d1 = v != 0; }
        else { d2 = v; have_d2 = v != 0; }
    }
    uint8_t cmd = (uint8_t)((want_d1 ? MS5837_CMD_CONVERT_D1 : MS5837_CMD_CONVERT_D2) + 2 * MS5837_OSR_INDEX);
    if (sensor_command(cmd) < 0) {
        sensor_ok = 0;
        sensor_retry_ms = millis();
        pending = CONV_NONE;
        return;
    }
    pending = want_d1 ? CONV_D1 : CONV_D2;
}

static uint8_t piston_fault(void)
{
    return piston_counts < PISTON_VALID_MIN_COUNTS || piston_counts > PISTON_VALID_MAX_COUNTS;
}

/* The duty the motor gets: the host's, or the failsafe's, never past a travel limit. */
static void apply_motor(void)
{
    int16_t duty = failsafe ? cfg.failsafe_duty_bp : cmd_duty_bp;
    if (piston_fault()) {
        /* no position: the limits cannot be enforced; the failsafe drives open loop for the
         * full-travel time and then stops */
        if (failsafe && millis() - failsafe_since_ms > cfg.full_travel_ms)
            duty = 0;
    } else {
        if (duty > 0 && piston_counts >= cfg.limit_high_counts)
            duty = 0;
        if (duty < 0 && piston_counts <= cfg.limit_low_counts)
            duty = 0;
    }
    uint16_t mag = (uint16_t)(duty < 0 ? -duty : duty);
    uint16_t ocr = (uint16_t)(((uint32_t)mag * PWM_TOP) / PROTO_DUTY_FULL_SCALE);
    digitalWrite(PIN_DIR, duty > 0 ? HIGH : LOW);
    OCR1A = ocr;
    applied_duty_bp = duty;
}

static void send(proto_frame *f)
{
    uint8_t out[PROTO_MAX_FRAME];
    f->seq = tx_seq++;
    size_t n = proto_encode(f, out);
    Serial.write(out, n);
}

static void send_info(void)
{
    proto_frame f;
    f.type = PROTO_INFO;
    f.u.info.firmware_version = FIRMWARE_VERSION;
    f.u.info.limit_low_counts = cfg.limit_low_counts;
    f.u.info.limit_high_counts = cfg.limit_high_counts;
    f.u.info.watchdog_ms = cfg.watchdog_ms;
    f.u.info.failsafe_duty_bp = cfg.failsafe_duty_bp;
    f.u.info.full_travel_ms = cfg.full_travel_ms;
    f.u.info.reset_cause = reset_cause_mirror;
    send(&f);
}

static void send_telemetry(uint32_t t_ms)
{
    proto_frame f;
    proto_telemetry *t = &f.u.telemetry;
    uint16_t status = 0;
    f.type = PROTO_TELEMETRY;
    t->t_ms = t_ms;
    if (sensor_ok && have_d1 && have_d2) {
        int32_t p, temp;
        ms5837_compensate(prom, d1, d2, 1, &p, &temp);
        t->pressure_pa = p * 10;
        t->temperature_centi_c = (int16_t)temp;
    } else {
        t->pressure_pa = 0;
        t->temperature_centi_c = 0;
        status |= ST_PRESSURE_FAULT;
    }
    t->piston_counts = piston_counts;
    t->duty_bp = applied_duty_bp;
    if (configured) status |= ST_CONFIGURED;
    if (failsafe) status |= ST_FAILSAFE;
    if (config_rejected) status |= ST_CONFIG_REJECTED;
    if (released) status |= ST_RELEASED;
    if (piston_fault()) {
        status |= ST_PISTON_FAULT;
    } else {
        if (piston_counts <= cfg.limit_low_counts) status |= ST_LIMIT_LOW;
        if (piston_counts >= cfg.limit_high_counts) status |= ST_LIMIT_HIGH;
    }
    t->status = status;
    t->rx_bad = (uint16_t)(rx.bad + rx_wrong_type);
    t->rx_ok = rx_ok;
    t->ack_seq = ack_seq;
    t->latency_us = latency_us;
    t->watchdog_trips = watchdog_trips;
    uint8_t i = tx_seq & 7;
    sent[i].seq = tx_seq;
    sent[i].valid = 1;
    sent[i].t_us = micros();
    send(&f);
}

static void handle(const proto_frame *f)
{
    switch (f->type) {
    case PROTO_MOTOR: {
        int16_t d = f->u.motor.duty_bp;
        if (d > PROTO_DUTY_FULL_SCALE) d = PROTO_DUTY_FULL_SCALE;
        if (d < -PROTO_DUTY_FULL_SCALE) d = -PROTO_DUTY_FULL_SCALE;
        cmd_duty_bp = d;
        last_motor_ms = millis();
        failsafe = 0;
        uint8_t i = f->u.motor.ref_seq & 7;
        if (sent[i].valid && sent[i].seq == f->u.motor.ref_seq) {
            uint32_t age = micros() - sent[i].t_us;
            latency_us = age > 65534UL ? 65534u : (uint16_t)age;
        } else {
            latency_us = 0xFFFF;
        }
        apply_motor();
        break;
    }
    case PROTO_CONFIG: {
        const proto_config *c = &f->u.config;
        int16_t fs = c->failsafe_duty_bp;
        if (c->limit_low_counts < c->limit_high_counts && c->limit_high_counts <= 1023u
            && c->watchdog_ms >= WATCHDOG_MS_MIN && c->watchdog_ms <= WATCHDOG_MS_MAX
            && fs >= -PROTO_DUTY_FULL_SCALE && fs <= PROTO_DUTY_FULL_SCALE) {
            cfg = *c;
            configured = 1;
            config_rejected = 0;
        } else {
            config_rejected = 1;
        }
        info_due = 1;
        apply_motor();
        break;
    }
    case PROTO_RELEASE:
        /* The last resort (the host's safety supervisor): drive the burn wire. Once. */
        if (f->u.release.key == PROTO_RELEASE_KEY && !released) {
            released = 1;
            released_since_ms = millis();
            digitalWrite(PIN_RELEASE, HIGH);
        }
        break;
    default: /* a device frame sent to the device: not for us */
        rx_wrong_type++;
        return;
    }
    rx_ok++;
    ack_seq = f->seq;
}

static void run_slot(uint32_t k)
{
    /* first thing in the slot, so that each conversion gets the whole 10 ms */
    uint8_t telemetry = (k % TELEMETRY_SLOTS) == 0;
    sensor_slot(!telemetry); /* telemetry slots read D1 and start D2, the others the reverse */
    piston_counts = (uint16_t)analogRead(PIN_POSITION);
    apply_motor();
    if (telemetry) {
        send_telemetry(k * (SLOT_US / 1000UL));
        if (info_due || ++frames_sent % INFO_EVERY_FRAMES == 0) {
            info_due = 0;
            send_info();
        }
    }
}

void setup(void)
{
    cfg.limit_low_counts = DEFAULT_LIMIT_LOW_COUNTS;
    cfg.limit_high_counts = DEFAULT_LIMIT_HIGH_COUNTS;
    cfg.watchdog_ms = DEFAULT_WATCHDOG_MS;
    cfg.failsafe_duty_bp = DEFAULT_FAILSAFE_DUTY_BP;
    cfg.full_travel_ms = DEFAULT_FULL_TRAVEL_MS;
    proto_decoder_init(&rx);

    /* motor off before anything else: Timer1 phase-correct PWM, TOP = ICR1 (mode 10) */
    pinMode(PIN_DIR, OUTPUT);
    pinMode(PIN_RELEASE, OUTPUT);
    digitalWrite(PIN_RELEASE, LOW);
    digitalWrite(PIN_DIR, LOW);
    pinMode(PIN_PWM, OUTPUT);
    TCCR1A = 0;
    TCCR1B = 0;
    ICR1 = PWM_TOP;
    OCR1A = 0;
    TCCR1A = _BV(COM1A1) | _BV(WGM11);
    TCCR1B = _BV(WGM13) | _BV(CS10);

    Serial.begin(SERIAL_BAUD);
    Wire.begin();
    Wire.setClock(400000UL);
    Wire.setWireTimeout(3000 /* us */, true /* reset the bus on a timeout */);
    sensor_init();
    sensor_retry_ms = millis();
    piston_counts = (uint16_t)analogRead(PIN_POSITION);
    last_motor_ms = millis(); /* the watchdog runs from boot: no host, full buoyancy */
    apply_motor();
    wdt_enable(WDTO_250MS);
    next_slot_us = micros();
    info_due = 1;
}

void loop(void)
{
    if (released && digitalRead(PIN_RELEASE) == HIGH && millis() - released_since_ms > RELEASE_BURN_MS)
        digitalWrite(PIN_RELEASE, LOW); /* the wire has burnt through: save the battery */
    wdt_reset();
    while (Serial.available() > 0) {
        proto_frame f;
        if (proto_feed(&rx, (uint8_t)Serial.read(), &f))
            handle(&f);
    }
    if (!failsafe && millis() - last_motor_ms > cfg.watchdog_ms) {
        failsafe = 1;
        failsafe_since_ms = millis();
        watchdog_trips++;
        apply_motor();
    }
    uint32_t now = micros();
    if ((int32_t)(now - next_slot_us) >= 0) {
        run_slot(slot);
        slot++;
        next_slot_us += SLOT_US;
        if ((int32_t)(now - next_slot_us) >= 0) {
            /* fell behind by a whole slot (should not happen): skip, keep the clock */
            uint32_t behind = (now - next_slot_us) / SLOT_US + 1;
            slot += behind;
            next_slot_us += behind * SLOT_US;
        }
    }
}
