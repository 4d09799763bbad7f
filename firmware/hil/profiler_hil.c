/* profiler-hil: the Profiler I/O board's firmware in simavr, wired to a simulated float.
 *
 *     profiler-hil FIRMWARE.elf [--speed X] [--step-us N] [--control-fd FD]
 *
 * The ATmega328P runs the real firmware (build/profiler_io.elf) at 16 MHz. Its UART0 is
 * bridged to a pseudo-terminal (the host's serial port, like the Uno's USB serial), its TWI
 * bus has an MS5837-30BA on it (the Bar30: reset, PROM, D1/D2 conversions with their
 * conversion time, ADC read), ADC0 is the piston position transmitter, and the motor duty is
 * read from the Timer1 registers (OCR1A / ICR1, COM1A1, pin 9 an output) and the direction
 * pin 7 (PD7).
 *
 * The plant runs in Python (sim/hil.py), which drives this harness over a control channel
 * (stdin/stdout, or --control-fd, a socket), one text line each way per step of AVR time:
 *
 *   harness -> rig   pty PATH                        at start and after each replug
 *   rig -> harness   s PRESSURE_PA TEMPERATURE_C ADC_MV   sensor inputs; run one step
 *   harness -> rig   t AVR_US DUTY_BP TX_BYTES RX_BYTES DROPPED_BYTES
 *                                                    after the step: its mean duty (basis
 *                                                    points, + = piston out), byte counts
 *   rig -> harness   c rx|tx N    corrupt the next N bytes (one bit flipped each)
 *                    d rx|tx N    drop the next N bytes (rx: host to AVR, tx: AVR to host)
 *                    u            unplug: the pty goes away     p   plug in a new pty
 *                    r            reset the AVR                 q   quit
 *
 * Pacing: each step ends no earlier than its AVR time / speed after the start on the wall
 * clock (speed 1: real time; 0: as fast as it goes). Like the real USB serial there is no
 * back-pressure: bytes nobody reads are dropped (counted).
 */
#define _GNU_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <pty.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <avr_adc.h>
#include <avr_ioport.h>
#include <avr_twi.h>
#include <avr_uart.h>
#include <sim_avr.h>
#include <sim_elf.h>

#include "ms5837.h"

#define F_CPU_HZ 16000000u
#define SERVICE_US 200u                 /* pty and PWM sampling period, AVR time */

/* ATmega328P data-space addresses */
#define REG_PORTD 0x2B
#define REG_DDRB 0x24
#define REG_TCCR1A 0x80
#define REG_ICR1L 0x86
#define REG_OCR1AL 0x88
#define BIT_COM1A1 7

static avr_t *avr;
static FILE *ctl_in, *ctl_out;

/* ---------------------------------------------------------------- the pty */

static int pty_master = -1, pty_slave = -1;
static char pty_name[256];
static avr_irq_t *uart_in_irq;
static int uart_xon = 1;
static uint8_t rx_buf[4096];            /* host -> AVR, waiting for the UART */
static size_t rx_head, rx_len;
static uint8_t tx_buf[4096];            /* AVR -> host, waiting for the pty */
static size_t tx_len;
static unsigned long tx_count, rx_count, dropped_count;
static struct { unsigned corrupt, drop; } fault_rx, fault_tx;
static uint32_t lcg = 12345;

static uint8_t flip(uint8_t b)
{
    lcg = lcg * 1103515245u + 12345u;
    return (uint8_t)(b ^ (1u << ((lcg >> 16) & 7)));
}

static void pty_open(void)
{
    if (openpty(&pty_master, &pty_slave, pty_name, NULL, NULL) < 0) {
        perror("openpty");
        exit(1);
    }
    /* raw before any host configures it, and kept open by us so that a host that goes
     * away does not hang the master up */
    struct termios t;
    tcgetattr(pty_slave, &t);
    cfmakeraw(&t);
    tcsetattr(pty_slave, TCSANOW, &t);
    fcntl(pty_master, F_SETFL, fcntl(pty_master, F_GETFL) | O_NONBLOCK);
    fprintf(ctl_out, "pty %s\n", pty_name);
    fflush(ctl_out);
}

static void pty_close(void)
{
    if (pty_master >= 0) close(pty_master);
    if (pty_slave >= 0) close(pty_slave);
    pty_master = pty_slave = -1;
    rx_len = rx_head = 0;
    tx_len = 0;
}

static void uart_out_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq; (void)param;
    uint8_t b = (uint8_t)value;
    tx_count++;
    if (fault_tx.drop) { fault_tx.drop--; return; }
    if (fault_tx.corrupt) { fault_tx.corrupt--; b = flip(b); }
    if (pty_master < 0 || tx_len >= sizeof tx_buf) { dropped_count++; return; }
    tx_buf[tx_len++] = b;
}

static void uart_xon_hook(struct avr_irq_t *irq, uint32_t value, void *param) { (void)irq; (void)value; (void)param; uart_xon = 1; }
static void uart_xoff_hook(struct avr_irq_t *irq, uint32_t value, void *param) { (void)irq; (void)value; (void)param; uart_xon = 0; }

static void pty_service(void)
{
    if (pty_master < 0)
        return;
    if (tx_len) {
        ssize_t n = write(pty_master, tx_buf, tx_len);
        if (n < 0) {
            /* nobody reads the port: like the Uno's USB serial, the bytes are lost */
            dropped_count += tx_len;
            tx_len = 0;
        } else {
            memmove(tx_buf, tx_buf + n, tx_len - (size_t)n);
            tx_len -= (size_t)n;
        }
    }
    if (rx_len == 0) {
        ssize_t n = read(pty_master, rx_buf, sizeof rx_buf);
        if (n > 0) {
            rx_head = 0;
            rx_len = (size_t)n;
        }
    }
    while (rx_len && uart_xon) {
        uint8_t b = rx_buf[rx_head++];
        rx_len--;
        rx_count++;
        if (fault_rx.drop) { fault_rx.drop--; continue; }
        if (fault_rx.corrupt) { fault_rx.corrupt--; b = flip(b); }
        avr_raise_irq(uart_in_irq, b);
    }
}

/* ---------------------------------------------------------------- the MS5837-30BA */

static uint16_t prom[MS5837_PROM_WORDS] = {0x1A << 5, 34982, 36352, 20328, 22354, 26646, 26146};
static uint32_t sensor_d1 = 0, sensor_d2 = 0;      /* what the current inputs convert to */
static uint8_t twi_selected;
static uint8_t read_buf[3], read_len, read_pos;
static uint32_t conv_value;
static avr_cycle_count_t conv_ready;
static int conv_valid;
static avr_irq_t *twi_in_irq;

/* typical conversion times, us, OSR 256 .. 8192 (the datasheet's maximum is ~20 % more) */
static const uint32_t conv_us[6] = {500, 1100, 2100, 4100, 8220, 16440};

static void sensor_set(double pressure_pa, double temperature_c)
{
    /* invert the datasheet's conversion: D2 for the temperature, then D1 for the pressure */
    int32_t p, t;
    int32_t want_t = (int32_t)(temperature_c * 100.0 + (temperature_c >= 0 ? 0.5 : -0.5));
    uint32_t lo = 0, hi = (1u << 24) - 1;
    while (lo < hi) {
        uint32_t mid = lo + (hi - lo) / 2;
        ms5837_compensate(prom, 4000000u, mid, 1, &p, &t);
        if (t < want_t) lo = mid + 1; else hi = mid;
    }
    sensor_d2 = lo;
    int32_t want_p = (int32_t)(pressure_pa / 10.0 + 0.5);
    lo = 0;
    hi = (1u << 24) - 1;
    while (lo < hi) {
        uint32_t mid = lo + (hi - lo) / 2;
        ms5837_compensate(prom, mid, sensor_d2, 1, &p, &t);
        if (p < want_p) lo = mid + 1; else hi = mid;
    }
    sensor_d1 = lo;
}

static void sensor_command(uint8_t cmd)
{
    read_len = read_pos = 0;
    if (cmd == MS5837_CMD_RESET) {
        conv_valid = 0;
    } else if (cmd >= MS5837_CMD_PROM_READ && cmd < MS5837_CMD_PROM_READ + 2 * MS5837_PROM_WORDS) {
        uint16_t w = prom[(cmd - MS5837_CMD_PROM_READ) / 2];
        read_buf[0] = (uint8_t)(w >> 8);
        read_buf[1] = (uint8_t)w;
        read_len = 2;
    } else if ((cmd & 0xF0) == MS5837_CMD_CONVERT_D1 || (cmd & 0xF0) == MS5837_CMD_CONVERT_D2) {
        unsigned osr = (cmd & 0x0F) / 2;
        if (osr > 5) osr = 5;
        conv_value = (cmd & 0xF0) == MS5837_CMD_CONVERT_D1 ? sensor_d1 : sensor_d2;
        conv_ready = avr->cycle + (avr_cycle_count_t)conv_us[osr] * (F_CPU_HZ / 1000000u);
        conv_valid = 1;
    } else if (cmd == MS5837_CMD_ADC_READ) {
        /* 0 when no conversion finished (a read too early), as the real sensor */
        uint32_t v = (conv_valid && avr->cycle >= conv_ready) ? conv_value : 0;
        read_buf[0] = (uint8_t)(v >> 16);
        read_buf[1] = (uint8_t)(v >> 8);
        read_buf[2] = (uint8_t)v;
        read_len = 3;
        conv_valid = 0;
    }
}

static void twi_hook(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq; (void)param;
    avr_twi_msg_irq_t v;
    v.u.v = value;
    if (v.u.twi.msg & TWI_COND_STOP)
        twi_selected = 0;
    if (v.u.twi.msg & TWI_COND_START) {
        twi_selected = 0;
        if ((v.u.twi.addr >> 1) == MS5837_ADDR) {
            twi_selected = v.u.twi.addr;
            avr_raise_irq(twi_in_irq, avr_twi_irq_msg(TWI_COND_ACK, twi_selected, 1));
        }
    }
    if (!twi_selected)
        return;
    if (v.u.twi.msg & TWI_COND_WRITE) {
        avr_raise_irq(twi_in_irq, avr_twi_irq_msg(TWI_COND_ACK, twi_selected, 1));
        sensor_command(v.u.twi.data);
    }
    if (v.u.twi.msg & TWI_COND_READ) {
        uint8_t b = read_pos < read_len ? read_buf[read_pos] : 0;
        read_pos++;
        avr_raise_irq(twi_in_irq, avr_twi_irq_msg(TWI_COND_READ, twi_selected, b));
    }
}

/* ---------------------------------------------------------------- the motor */

static int64_t duty_sum;
static uint32_t duty_samples;

static int32_t duty_now(void)
{
    uint8_t *d = avr->data;
    uint16_t top = (uint16_t)(d[REG_ICR1L] | (d[REG_ICR1L + 1] << 8));
    uint16_t ocr = (uint16_t)(d[REG_OCR1AL] | (d[REG_OCR1AL + 1] << 8));
    int enabled = (d[REG_TCCR1A] & (1 << BIT_COM1A1)) && (d[REG_DDRB] & (1 << 1));
    if (!enabled || top == 0)
        return 0;
    if (ocr > top)
        ocr = top;
    int32_t duty = (int32_t)((uint32_t)ocr * 10000u / top);
    return (d[REG_PORTD] & (1 << 7)) ? duty : -duty; /* pin 7 = PD7: HIGH drives the piston out */
}

static avr_cycle_count_t service_timer(struct avr_t *a, avr_cycle_count_t when, void *param)
{
    (void)a; (void)param;
    pty_service();
    duty_sum += duty_now();
    duty_samples++;
    return when + (avr_cycle_count_t)SERVICE_US * (F_CPU_HZ / 1000000u);
}

/* ---------------------------------------------------------------- main */

static double wall_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

static void quiet_logger(struct avr_t *a, const int level, const char *format, va_list ap)
{
    (void)a;
    /* simavr 1.6 warns at every OCR1A write that it has no PWM model for Timer1 mode 10
     * (phase correct, TOP = ICR1): the registers are right, the duty is read from them */
    if (level <= LOG_WARNING && !strstr(format, "UNSUPPORTED"))
        vfprintf(stderr, format, ap);
}

int main(int argc, char **argv)
{
    const char *elf = NULL;
    double speed = 1.0;
    unsigned step_us = 5000;
    int control_fd = -1;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--speed") && i + 1 < argc) speed = atof(argv[++i]);
        else if (!strcmp(argv[i], "--step-us") && i + 1 < argc) step_us = (unsigned)atoi(argv[++i]);
        else if (!strcmp(argv[i], "--control-fd") && i + 1 < argc) control_fd = atoi(argv[++i]);
        else elf = argv[i];
    }
    if (!elf || step_us < SERVICE_US) {
        fprintf(stderr, "usage: %s FIRMWARE.elf [--speed X] [--step-us N>=%u] [--control-fd FD]\n",
                argv[0], SERVICE_US);
        return 2;
    }
    if (control_fd >= 0) {
        ctl_in = fdopen(control_fd, "r");
        ctl_out = fdopen(dup(control_fd), "w");
    } else {
        ctl_in = stdin;
        ctl_out = stdout;
    }
    if (!ctl_in || !ctl_out) {
        perror("control channel");
        return 2;
    }
    avr_global_logger_set(quiet_logger);

    elf_firmware_t fw;
    memset(&fw, 0, sizeof fw);
    if (elf_read_firmware(elf, &fw) != 0) {
        fprintf(stderr, "%s: cannot read the firmware\n", elf);
        return 1;
    }
    avr = avr_make_mcu_by_name("atmega328p");
    if (!avr) {
        fprintf(stderr, "simavr has no atmega328p\n");
        return 1;
    }
    avr_init(avr);
    avr_load_firmware(avr, &fw);
    avr->frequency = F_CPU_HZ;
    avr->vcc = avr->avcc = avr->aref = 5000;
    avr->log = LOG_WARNING;

    uint32_t flags = 0;
    avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
    flags &= ~(uint32_t)AVR_UART_FLAG_STDIO;   /* the UART is ours, not the console's */
    avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), uart_out_hook, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON), uart_xon_hook, NULL);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF), uart_xoff_hook, NULL);
    uart_in_irq = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
    avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_OUTPUT), twi_hook, NULL);
    twi_in_irq = avr_io_getirq(avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_INPUT);
    avr_irq_t *adc0 = avr_io_getirq(avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC0);
    uint16_t crc = ms5837_crc4(prom);
    prom[0] = (uint16_t)((prom[0] & 0x0FFF) | (crc << 12));
    sensor_set(101325.0, 20.0);
    avr_raise_irq(adc0, 2500);

    pty_open();
    avr_cycle_timer_register_usec(avr, SERVICE_US, service_timer, NULL);

    double wall0 = wall_s();
    avr_cycle_count_t step_cycles = (avr_cycle_count_t)step_us * (F_CPU_HZ / 1000000u);
    avr_cycle_count_t elapsed = 0;      /* AVR time since start, cycles (a reset does not rewind it) */
    char line[256];
    while (fgets(line, sizeof line, ctl_in)) {
        char dir[8];
        unsigned n;
        double pressure_pa, temperature_c, adc_mv;
        if (line[0] == 's' && sscanf(line + 1, "%lf %lf %lf", &pressure_pa, &temperature_c, &adc_mv) == 3) {
            sensor_set(pressure_pa, temperature_c);
            avr_raise_irq(adc0, (uint32_t)(adc_mv < 0 ? 0 : adc_mv > 5000 ? 5000 : adc_mv + 0.5));
            avr_cycle_count_t target = avr->cycle + step_cycles;
            elapsed += step_cycles;
            duty_sum = 0;
            duty_samples = 0;
            while (avr->cycle < target) {
                int state = avr_run(avr);
                if (state == cpu_Done || state == cpu_Crashed) {
                    fprintf(stderr, "the AVR stopped (state %d) at cycle %llu\n", state,
                            (unsigned long long)avr->cycle);
                    return 1;
                }
            }
            if (speed > 0) {
                double due = wall0 + (double)elapsed / F_CPU_HZ / speed;
                double wait = due - wall_s();
                if (wait > 0) {
                    struct timespec ts = {(time_t)wait, (long)((wait - (time_t)wait) * 1e9)};
                    nanosleep(&ts, NULL);
                }
            }
            int32_t duty = duty_samples ? (int32_t)(duty_sum / (int64_t)duty_samples) : duty_now();
            fprintf(ctl_out, "t %llu %d %lu %lu %lu\n",
                    (unsigned long long)(elapsed / (F_CPU_HZ / 1000000u)), duty, tx_count, rx_count,
                    dropped_count);
            fflush(ctl_out);
        } else if ((line[0] == 'c' || line[0] == 'd') && sscanf(line + 1, "%7s %u", dir, &n) == 2) {
            int rx = !strcmp(dir, "rx");
            if (line[0] == 'c') { if (rx) fault_rx.corrupt += n; else fault_tx.corrupt += n; }
            else { if (rx) fault_rx.drop += n; else fault_tx.drop += n; }
        } else if (line[0] == 'u') {
            pty_close();
        } else if (line[0] == 'p') {
            if (pty_master < 0)
                pty_open();
        } else if (line[0] == 'r') {
            avr_reset(avr);
            uart_xon = 1;
            /* a reset clears the cycle timers: the pty service starts again */
            avr_cycle_timer_cancel(avr, service_timer, NULL);
            avr_cycle_timer_register_usec(avr, SERVICE_US, service_timer, NULL);
        } else if (line[0] == 'q') {
            break;
        } else {
            fprintf(stderr, "profiler-hil: unknown command: %s", line);
        }
    }
    pty_close();
    return 0;
}
