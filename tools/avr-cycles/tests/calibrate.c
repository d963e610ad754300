/* Calibration of tools/avr-cycles against the ATmega328P datasheet's instruction timings
 * (tests/tests/it/avr_cycles.rs checks each row): an empty region is 0 cycles, nop 1, rjmp 2,
 * lds + sts 4 (2 + 2), call + ret of an empty function 8 (4 + 4), mul + clr 3 (2 + 1). */
#include "avr_cycles.h"

volatile uint8_t v;
float in[3] = {1.5f, -2.25f, 1e-3f};

__attribute__((noinline)) void empty(void)
{
    __asm__ __volatile__("");
}

int main(void)
{
    CYC_MEASURE("empty", (void)0);
    CYC_MEASURE("nop", __asm__ __volatile__("nop"));
    CYC_MEASURE("10 nop", __asm__ __volatile__("nop\n\tnop\n\tnop\n\tnop\n\tnop\n\t"
                                               "nop\n\tnop\n\tnop\n\tnop\n\tnop"));
    CYC_MEASURE("rjmp", __asm__ __volatile__("rjmp .+0"));
    CYC_MEASURE("lds sts", v = v);
    CYC_MEASURE("call ret", empty());
    CYC_MEASURE("mul clr", __asm__ __volatile__("mul r24, r24\n\tclr r1" ::: "r0", "r1"));
    CYC_PRINT("in", in, 3);
    return 3;
}
