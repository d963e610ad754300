/* simavr_shim.c: the part of armgen-hil that talks to libsimavr (its structs are not a
 * stable ABI, so Rust sees only these functions). One simulated ATmega328P at 16 MHz with:
 *
 *   - a write hook on GPIOR0, the doorbell of tools/hil/firmware/armgen_hil_io.h;
 *   - a notify hook on the TIMER1_COMPA interrupt's running line: the tick's interrupt
 *     service routine entered (simavr also raises the vector's pending line for compare
 *     matches while the interrupt is disabled, e.g. under the Arduino core's PWM setup).
 *
 * Each hook appends an event (kind, value, cycle) to a queue; hil_run executes instructions
 * until the queue is not empty or a cycle limit is reached, so the host sees every event
 * before the firmware executes the instruction after it.
 */
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <sim_avr.h>
#include <sim_elf.h>
#include <sim_interrupts.h>
#include <sim_io.h>
#include <sim_irq.h>

#define GPIOR0_ADDR 0x3e
#define TIMER1_COMPA_VECTOR 11
#define QUEUE 64

enum { EV_DOORBELL = 1, EV_TICK = 2 };

struct hil_event {
    int kind;
    uint32_t value;
    uint64_t cycle;
};

struct hil {
    avr_t *avr;
    struct hil_event queue[QUEUE];
    int head, len, overflow;
};

static void push(struct hil *h, int kind, uint32_t value)
{
    if (h->len == QUEUE) {
        h->overflow = 1;
        return;
    }
    h->queue[(h->head + h->len) % QUEUE] = (struct hil_event){kind, value, h->avr->cycle};
    h->len++;
}

static void on_doorbell(struct avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
    (void)avr, (void)addr;
    push((struct hil *)param, EV_DOORBELL, v);
}

static void on_compa(struct avr_irq_t *irq, uint32_t value, void *param)
{
    (void)irq;
    if (value)
        push((struct hil *)param, EV_TICK, 0);
}

/* simavr's default sleep callback usleep()s to keep the simulation at real time; the
 * simulated time needs no such pacing (the cycle count still jumps to the next timer). */
static void no_sleep(struct avr_t *avr, avr_cycle_count_t how_long)
{
    (void)avr, (void)how_long;
}

static void quiet_logger(struct avr_t *avr, const int level, const char *format, va_list ap)
{
    (void)avr;
    if (level <= LOG_ERROR)
        vfprintf(stderr, format, ap);
}

/* Returns NULL (with a message on stderr) when the ELF cannot be loaded. */
struct hil *hil_open(const char *elf)
{
    elf_firmware_t firmware;
    struct hil *h;
    avr_irq_t *irq;
    avr_global_logger_set(quiet_logger);
    memset(&firmware, 0, sizeof firmware);
    if (elf_read_firmware(elf, &firmware) != 0) {
        fprintf(stderr, "armgen-hil: cannot read %s as an AVR ELF\n", elf);
        return NULL;
    }
    h = calloc(1, sizeof *h);
    if (!h)
        return NULL;
    h->avr = avr_make_mcu_by_name("atmega328p");
    if (!h->avr) {
        fprintf(stderr, "armgen-hil: simavr has no atmega328p core\n");
        free(h);
        return NULL;
    }
    avr_init(h->avr);
    h->avr->frequency = 16000000;
    h->avr->sleep = no_sleep;
    avr_load_firmware(h->avr, &firmware);
    avr_register_io_write(h->avr, GPIOR0_ADDR, on_doorbell, h);
    irq = avr_get_interrupt_irq(h->avr, TIMER1_COMPA_VECTOR);
    if (!irq) {
        fprintf(stderr, "armgen-hil: simavr has no TIMER1_COMPA interrupt\n");
        free(h);
        return NULL;
    }
    avr_irq_register_notify(irq + AVR_INT_IRQ_RUNNING, on_compa, h);
    return h;
}

void hil_close(struct hil *h)
{
    if (h) {
        avr_terminate(h->avr);
        free(h);
    }
}

/* Runs until an event is queued or the cycle count reaches `until`. Returns 0 when an event
 * or the limit was reached, 1 when the CPU crashed, 2 when it stopped (sleep with interrupts
 * off), 3 when the event queue overflowed. */
int hil_run(struct hil *h, uint64_t until)
{
    int state = cpu_Running;
    while (h->len == 0 && h->avr->cycle < until) {
        state = avr_run(h->avr);
        if (state == cpu_Crashed)
            return 1;
        if (state == cpu_Done)
            return 2;
    }
    return h->overflow ? 3 : 0;
}

/* Pops the oldest event: 1 with *kind, *value and *cycle set, 0 when there is none. */
int hil_next_event(struct hil *h, int *kind, uint32_t *value, uint64_t *cycle)
{
    if (h->len == 0)
        return 0;
    *kind = h->queue[h->head].kind;
    *value = h->queue[h->head].value;
    *cycle = h->queue[h->head].cycle;
    h->head = (h->head + 1) % QUEUE;
    h->len--;
    return 1;
}

uint64_t hil_cycle(const struct hil *h)
{
    return h->avr->cycle;
}

uint32_t hil_pc(const struct hil *h)
{
    return h->avr->pc;
}

/* Copies n bytes to or from data memory at addr (a data-space address, 0x100 and up for
 * RAM). Returns 0, or -1 when the range is outside the chip's memory. */
int hil_write(struct hil *h, uint32_t addr, const uint8_t *bytes, uint32_t n)
{
    if (addr + n > (uint32_t)h->avr->ramend + 1)
        return -1;
    memcpy(h->avr->data + addr, bytes, n);
    return 0;
}

int hil_read(const struct hil *h, uint32_t addr, uint8_t *bytes, uint32_t n)
{
    if (addr + n > (uint32_t)h->avr->ramend + 1)
        return -1;
    memcpy(bytes, h->avr->data + addr, n);
    return 0;
}
