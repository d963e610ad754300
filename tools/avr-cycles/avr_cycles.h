/* avr_cycles.h: the firmware side of armgen's AVR cycle counter (tools/avr-cycles).
 *
 * A test program for the ATmega328P includes this header and marks what to count:
 *
 *     CYC_MEASURE("gravity <= 4500", arm_gravity(q, g));   // label, optional budget
 *     CYC_PRINT("g", g, 3);                                 // float values, for checks
 *
 * and returns its status from main(). The host runner (runner.c, on libsimavr) counts the
 * CPU cycles between the two markers around each statement and prints them per label.
 *
 * The protocol uses three general-purpose I/O registers, which nothing else on the chip uses
 * (so the markers are harmless on a real board):
 *
 *   GPIOR0  any write: start of a counted region (one `out`, 1 cycle, subtracted by the host)
 *   GPIOR1  any write: end of the region
 *   GPIOR2  a byte stream: 0x01 label... 0x00 names the next region; 0x02 name... 0x00 opens
 *           an array of printed values; 0x03 b0 b1 b2 b3 is one float of it (little endian);
 *           0x04 s is the exit status (sent by the exit hook below, then the CPU sleeps with
 *           interrupts off, which ends the simulation).
 *
 * Labels and names live in flash (PSTR), so they cost no RAM. The markers are volatile asm
 * with a "memory" clobber: what the statement reads from and writes to memory stays inside
 * the region. Values computed in registers can still move across them; pin those with
 * CYC_KEEP(x).
 */
#ifndef ARMGEN_AVR_CYCLES_H
#define ARMGEN_AVR_CYCLES_H

#include <avr/io.h>
#include <avr/pgmspace.h>
#include <stdint.h>
#include <string.h>

#define CYC_TAG_LABEL 0x01
#define CYC_TAG_ARRAY 0x02
#define CYC_TAG_VALUE 0x03
#define CYC_TAG_EXIT 0x04

static inline void cyc_send_byte(uint8_t b)
{
    GPIOR2 = b;
}

static inline void cyc_send_string_P(uint8_t tag, const char *s)
{
    char c;
    cyc_send_byte(tag);
    while ((c = (char)pgm_read_byte(s++)) != 0)
        cyc_send_byte((uint8_t)c);
    cyc_send_byte(0);
}

static inline void cyc_print_floats_P(const char *name, const float *v, int n)
{
    int i, k;
    cyc_send_string_P(CYC_TAG_ARRAY, name);
    for (i = 0; i < n; ++i) {
        uint8_t b[4];
        memcpy(b, &v[i], 4);
        cyc_send_byte(CYC_TAG_VALUE);
        for (k = 0; k < 4; ++k)
            cyc_send_byte(b[k]);
    }
}

#define CYC_START() __asm__ __volatile__("out %0, r1" ::"I"(_SFR_IO_ADDR(GPIOR0)) : "memory")
#define CYC_STOP() __asm__ __volatile__("out %0, r1" ::"I"(_SFR_IO_ADDR(GPIOR1)) : "memory")

/* Forces `x` to be computed (into registers or memory) at this point. */
#define CYC_KEEP(x) __asm__ __volatile__("" : "+r"(x)::"memory")

/* Counts the cycles of `...` (one or more statements) under `label`. A label of the form
 * "name <= N" is a budget: the runner fails when the largest count of `name` exceeds N. */
#define CYC_MEASURE(label, ...)                                                                \
    do {                                                                                       \
        cyc_send_string_P(CYC_TAG_LABEL, PSTR(label));                                         \
        CYC_START();                                                                           \
        __VA_ARGS__;                                                                           \
        CYC_STOP();                                                                            \
    } while (0)

/* Prints `n` floats of `v` on the host as `name[i] = value` (%.9g: exact for float). */
#define CYC_PRINT(name, v, n) cyc_print_floats_P(PSTR(name), (v), (n))

/* The exit hook: avr-libc's exit() runs the .fini sections in order after main() returns
 * (the status still in r24), before its own endless loop; this one reports the status and
 * sleeps with interrupts off, which stops simavr. */
__attribute__((naked, used, section(".fini1"))) static void cyc_exit_hook(void)
{
    __asm__ __volatile__("cli\n\t"
                         "mov r25, r24\n\t"
                         "ldi r24, %1\n\t"
                         "out %0, r24\n\t"
                         "out %0, r25\n\t"
                         "sleep\n\t" ::"I"(_SFR_IO_ADDR(GPIOR2)),
                         "M"(CYC_TAG_EXIT));
}

#endif /* ARMGEN_AVR_CYCLES_H */
