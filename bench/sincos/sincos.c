/* ns per call of a double header's sincos kernel on six angles, against libm's sin and cos
 * (the same header built with -DARMGEN_LIBM_TRIG, whose sincos calls them): best of seven
 * runs of CALLS calls, each on angles shifted by its index (so that nothing is hoisted out
 * of the loop; the calls are independent, as a loop over states would make them). bench/run_all.sh (part sincos) builds it:
 *   cc -O3 [flags] -I DIR -DHEADER='"sofyan3dof.h"' -DPREFIX=sofyan3dof sincos.c -lm
 * and prints one line: the ns per call. */
#define _POSIX_C_SOURCE 199309L /* clock_gettime under -std=c99 */
#include <stdio.h>
#include <time.h>
#include HEADER

#define CAT2(a, b) a##b
#define CAT(a, b) CAT2(a, b)
#define SINCOS CAT(PREFIX, _sincos)
#define CALLS 2000000L

static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

int main(void)
{
    const double base[6] = {0.3, -1.2, 2.5, 0.01, -3.0, 1.5707963267948966};
    double x[6], s[6], c[6];
    volatile double sink = 0.0;
    double best = 1e300;
    int run, i;
    for (run = 0; run < 7; ++run) {
        double t0 = now(), acc = 0.0;
        long k;
        for (k = 0; k < CALLS; ++k) {
            for (i = 0; i < 6; ++i)
                x[i] = base[i] + 1e-6 * (double)(k & 1023);
            SINCOS(x, 6, s, c);
            acc += s[k % 6] + c[(k + 3) % 6];
        }
        sink += acc;
        {
            double ns = (now() - t0) / (double)CALLS;
            if (ns < best)
                best = ns;
        }
    }
    printf("%.1f\n", best);
    return sink == 12345.0;
}
