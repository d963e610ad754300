/* armgen's generated C for a URDF arm (models/ur5.urdf, models/panda.urdf) in the peer harness
 * calling convention (../shared/peers/harness/peer_bench.h); bench/peers/run_urdf.sh builds it
 * once per model with
 *   -DARM_HEADER='"ur5.h"' -DARM_PREFIX=ur5 -DARM_DOF=UR5_DOF -DARM_PEER_MODEL='"ur5"'
 * The wrappers are those of sofyan3dof_adapter.c (read its comment): one TU with the
 * header-only functions, FD / FD_jac write NaN when a pivot guard fails, FD_jac copies the
 * lower blocks of linearize's A and B.
 */
#include <math.h>

#include "peer_bench.h"
#include ARM_HEADER

#define CAT2(a, b) a##b
#define CAT(a, b) CAT2(a, b)
#define FN(name) CAT(ARM_PREFIX, CAT(_, name))
#define N ARM_DOF

const char *const PEER_TOOL = "armgen";
const char *const PEER_MODEL = ARM_PEER_MODEL;
const int PEER_NDOF = N;

static void fill_nan(double *out, int n) {
  for (int i = 0; i < n; ++i) out[i] = NAN;
}

static void w_M(const double *in, double *out) { FN(mass_matrix)(in, out); }
static void w_G(const double *in, double *out) { FN(gravity)(in, out); }
static void w_Cqd(const double *in, double *out) { FN(coriolis)(in, in + N, out); }
static void w_nle(const double *in, double *out) { FN(nonlinear_effects)(in, in + N, out); }
static void w_ID(const double *in, double *out) {
  FN(inverse_dynamics)(in, in + N, in + 2 * N, out);
}
static void w_FD(const double *in, double *out) {
  if (FN(forward_dynamics)(in, in + N, in + 2 * N, out) != 0) fill_nan(out, N);
}
static void w_FD_jac(const double *in, double *out) {
  double A[4 * N * N], B[2 * N * N];
  if (FN(linearize)(in, in + N, in + 2 * N, A, B) != 0) {
    fill_nan(out, 3 * N * N);
    return;
  }
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) {
      out[i * N + j] = A[(N + i) * 2 * N + j];
      out[N * N + i * N + j] = A[(N + i) * 2 * N + N + j];
      out[2 * N * N + i * N + j] = B[(N + i) * N + j];
    }
}

const peer_entry PEER_FUNCS[] = {
    {"M", w_M, N, N * N},
    {"G", w_G, N, N},
    {"Cqd", w_Cqd, 2 * N, N},
    {"nle", w_nle, 2 * N, N},
    {"ID", w_ID, 3 * N, N},
    {"FD", w_FD, 3 * N, N},
    {"FD_jac", w_FD_jac, 3 * N, 3 * N * N},
};
const int PEER_NFUNCS = (int)(sizeof PEER_FUNCS / sizeof PEER_FUNCS[0]);
