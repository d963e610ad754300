/* The libm part of armgen's arm3 functions, alone, in the peer harness (peer_bench.h), to see
 * where the time goes: each function here makes exactly the libm calls that the compiled
 * armgen function makes (objdump of the adapter: M = 3 cos, G = 2 cos, Cqd / nle / ID / FD /
 * FD_jac = 2 sincos, gcc having merged each sin(x)/cos(x) pair) and nothing else, plus "call"
 * (harness loop + indirect call + one store). Built as bench_libm_floor by run.sh (not named
 * *_arm3, so check_agreement.py does not pick it up).
 */
#include <math.h>

#include "peer_bench.h"

const char *const PEER_TOOL = "libm-floor";
const char *const PEER_MODEL = "arm3";
const int PEER_NDOF = 3;

void floor_call(const double *in, double *out) { out[0] = in[1]; }

/* as armgen's mass_matrix: cos q2, cos q3, cos(q2 + q3) */
void floor_cos3(const double *in, double *out) {
  out[0] = cos(in[1]);
  out[1] = cos(in[2]);
  out[2] = cos(in[1] + in[2]);
}

/* as armgen's gravity: cos q2, cos(q2 + q3) */
void floor_cos2(const double *in, double *out) {
  out[0] = cos(in[1]);
  out[1] = cos(in[1] + in[2]);
}

/* as armgen's Coriolis .. linearize: sin/cos of q2 and of q3 (gcc: 2 sincos calls) */
void floor_sincos2(const double *in, double *out) {
  out[0] = sin(in[1]);
  out[1] = cos(in[1]);
  out[2] = sin(in[2]);
  out[3] = cos(in[2]);
}

const peer_entry PEER_FUNCS[] = {
    {"call", floor_call, 3, 1},
    {"cos3", floor_cos3, 3, 3},
    {"cos2", floor_cos2, 3, 2},
    {"sincos2", floor_sincos2, 3, 4},
};
const int PEER_NFUNCS = (int)(sizeof PEER_FUNCS / sizeof PEER_FUNCS[0]);
