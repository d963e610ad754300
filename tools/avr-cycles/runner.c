/* runner.c: the host side of armgen's AVR cycle counter (tools/avr-cycles).
 *
 *   avr-cycles-runner FIRMWARE.elf [MAX_CYCLES]
 *
 * Loads the ELF into simavr's ATmega328P at 16 MHz, runs it until the firmware's exit hook
 * (avr_cycles.h), and prints, in the order labels first appear:
 *
 *   <label>  <min>..<max> cycles  <us> us  n=<count>  mean=<mean>
 *   <name>[<i>] = <value>
 *   exit <status>
 *
 * A label "name <= N" is shown as "name" with "budget N: met" or "OVER"; the exit status is
 * 0 when the firmware returned 0, every budget is met and the run ended normally (1 for a
 * budget or a non-zero firmware status, 2 for a crash, a cycle limit or a protocol error).
 *
 * Counting: simavr calls an I/O write hook while it executes the `out`, before it adds that
 * instruction's cycle to avr->cycle. So the value read at STOP minus the value read at START
 * is the region's code plus the START `out` itself, and the runner subtracts that 1 cycle.
 * tests/tests/it/avr_cycles.rs calibrates it against the datasheet (nop = 1, rjmp = 2, ...).
 */
#include <inttypes.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <sim_avr.h>
#include <sim_elf.h>
#include <sim_io.h>

#define GPIOR0_ADDR 0x3e /* data-space addresses: I/O 0x1e, 0x2a, 0x2b + 0x20 */
#define GPIOR1_ADDR 0x4a
#define GPIOR2_ADDR 0x4b

#define MAX_LABELS 256
#define MAX_TEXT 128

struct label {
    char name[MAX_TEXT];
    long budget; /* -1: none */
    uint64_t min, max, sum, count;
};

static struct label labels[MAX_LABELS];
static int n_labels;
static int current = -1;
static uint64_t start_cycle;
static int in_region;
static int protocol_error;

/* The byte stream on GPIOR2. */
enum { IDLE, LABEL, ARRAY, VALUE, EXIT };
static int stream_state = IDLE;
static char text[MAX_TEXT];
static int text_len;
static char array_name[MAX_TEXT];
static int array_index;
static uint8_t value_bytes[4];
static int value_len;
static int exited;
static int exit_status;

static void fail_protocol(const char *why)
{
    if (!protocol_error)
        fprintf(stderr, "avr-cycles: protocol error: %s\n", why);
    protocol_error = 1;
}

static int find_label(const char *written)
{
    char name[MAX_TEXT];
    long budget = -1;
    const char *le = strstr(written, " <= ");
    int i;
    if (le) {
        size_t n = (size_t)(le - written);
        memcpy(name, written, n);
        name[n] = 0;
        budget = strtol(le + 4, NULL, 10);
    } else {
        snprintf(name, sizeof name, "%s", written);
    }
    for (i = 0; i < n_labels; ++i)
        if (strcmp(labels[i].name, name) == 0) {
            if (budget >= 0)
                labels[i].budget = budget;
            return i;
        }
    if (n_labels == MAX_LABELS) {
        fail_protocol("more than 256 labels");
        return -1;
    }
    snprintf(labels[n_labels].name, MAX_TEXT, "%s", name);
    labels[n_labels].budget = budget;
    labels[n_labels].min = UINT64_MAX;
    return n_labels++;
}

static void on_start(struct avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
    (void)addr, (void)v, (void)param;
    if (in_region || current < 0)
        fail_protocol("a region started without a label or inside another region");
    in_region = 1;
    start_cycle = avr->cycle;
}

static void on_stop(struct avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
    uint64_t cycles;
    struct label *l;
    (void)addr, (void)v, (void)param;
    if (!in_region || current < 0) {
        fail_protocol("a region ended that had not started");
        return;
    }
    in_region = 0;
    cycles = avr->cycle - start_cycle - 1;
    l = &labels[current];
    if (cycles < l->min)
        l->min = cycles;
    if (cycles > l->max)
        l->max = cycles;
    l->sum += cycles;
    l->count++;
    current = -1;
}

static void on_byte(struct avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
    (void)avr, (void)addr, (void)param;
    switch (stream_state) {
    case IDLE:
        if (v == 0x01 || v == 0x02) {
            stream_state = v == 0x01 ? LABEL : ARRAY;
            text_len = 0;
        } else if (v == 0x03) {
            if (!array_name[0])
                fail_protocol("a value outside an array");
            stream_state = VALUE;
            value_len = 0;
        } else if (v == 0x04) {
            stream_state = EXIT;
        } else {
            fail_protocol("an unknown tag");
        }
        break;
    case LABEL:
    case ARRAY:
        if (v != 0) {
            if (text_len < MAX_TEXT - 1)
                text[text_len++] = (char)v;
            break;
        }
        text[text_len] = 0;
        if (stream_state == LABEL) {
            current = find_label(text);
        } else {
            snprintf(array_name, sizeof array_name, "%s", text);
            array_index = 0;
        }
        stream_state = IDLE;
        break;
    case VALUE: {
        float f;
        value_bytes[value_len++] = v;
        if (value_len == 4) {
            memcpy(&f, value_bytes, 4);
            printf("  %s[%d] = %.9g\n", array_name, array_index++, (double)f);
            stream_state = IDLE;
        }
        break;
    }
    case EXIT:
        exit_status = v;
        exited = 1;
        stream_state = IDLE;
        break;
    }
}

/* simavr logs "Loaded N .text" and the like whatever the level: keep errors only. */
static void quiet_logger(struct avr_t *avr, const int level, const char *format, va_list ap)
{
    (void)avr;
    if (level <= LOG_ERROR)
        vfprintf(stderr, format, ap);
}

int main(int argc, char **argv)
{
    elf_firmware_t firmware;
    avr_t *avr;
    uint64_t limit = 1000000000ull;
    int state = cpu_Running, i, failed = 0;
    if (argc < 2 || argc > 3) {
        fprintf(stderr, "usage: %s FIRMWARE.elf [MAX_CYCLES]\n", argv[0]);
        return 2;
    }
    if (argc == 3)
        limit = strtoull(argv[2], NULL, 10);
    avr_global_logger_set(quiet_logger);
    memset(&firmware, 0, sizeof firmware);
    if (elf_read_firmware(argv[1], &firmware) != 0) {
        fprintf(stderr, "avr-cycles: cannot read %s as an AVR ELF\n", argv[1]);
        return 2;
    }
    avr = avr_make_mcu_by_name("atmega328p");
    if (!avr) {
        fprintf(stderr, "avr-cycles: simavr has no atmega328p core\n");
        return 2;
    }
    avr_init(avr);
    avr->frequency = 16000000;
    avr_load_firmware(avr, &firmware);
    avr_register_io_write(avr, GPIOR0_ADDR, on_start, NULL);
    avr_register_io_write(avr, GPIOR1_ADDR, on_stop, NULL);
    avr_register_io_write(avr, GPIOR2_ADDR, on_byte, NULL);

    while (!exited && state != cpu_Done && state != cpu_Crashed && avr->cycle < limit)
        state = avr_run(avr);

    for (i = 0; i < n_labels; ++i) {
        struct label *l = &labels[i];
        if (l->count == 0)
            continue;
        printf("  %-48s ", l->name);
        if (l->min == l->max)
            printf("%" PRIu64 " cycles", l->max);
        else
            printf("%" PRIu64 "..%" PRIu64 " cycles", l->min, l->max);
        printf("  %.1f us  n=%" PRIu64 "  mean=%.1f", (double)l->max / 16.0, l->count,
               (double)l->sum / (double)l->count);
        if (l->budget >= 0) {
            int met = l->max <= (uint64_t)l->budget;
            printf("  budget %ld: %s", l->budget, met ? "met" : "OVER");
            if (!met)
                failed = 1;
        }
        printf("\n");
    }
    printf("  total %" PRIu64 " cycles simulated\n", (uint64_t)avr->cycle);
    if (!exited) {
        if (state == cpu_Crashed)
            fprintf(stderr, "avr-cycles: the firmware crashed at pc 0x%04x\n", avr->pc);
        else if (avr->cycle >= limit)
            fprintf(stderr, "avr-cycles: still running after %" PRIu64 " cycles\n", limit);
        else
            fprintf(stderr, "avr-cycles: the firmware stopped without reporting a status\n");
        return 2;
    }
    printf("exit %d\n", exit_status);
    if (protocol_error)
        return 2;
    if (exit_status != 0) {
        fprintf(stderr, "avr-cycles: the firmware returned %d\n", exit_status);
        return 1;
    }
    return failed;
}
