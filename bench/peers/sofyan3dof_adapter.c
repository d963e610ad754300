/* armgen's generated C for the paper's 3-DOF arm (model sofyan3dof = the peers' "arm3") in the
 * peer harness calling convention (../shared/peers/harness/peer_bench.h).
 *
 * Build (run.sh does this):
 *   armgen emit models/sofyan3dof.ron --c BUILD/sofyan3dof.h --real f64
 *   bash ../shared/peers/harness/build_bench.sh BUILD/bench_armgen_arm3 bench/peers/sofyan3dof_adapter.c
 * with -I BUILD in CFLAGS (or the header next to this file) so that "sofyan3dof.h" is found.
 *
 * One translation unit for our code: the generated header is header-only (every function is
 * `static inline`), so it is compiled inside this adapter TU, just as each peer's generated .c file
 * is one TU holding its functions plus their PEER_FUNCS table. The harness driver (peer_bench.c)
 * is a separate TU and there is no LTO, so calls go through the function pointers in PEER_FUNCS
 * and cannot be hoisted or removed by the timing loop.
 *
 * in = [q | qd | u] (3 each), u = qdd for ID, tau for FD / FD_jac; outputs row-major.
 *
 * FD / FD_jac: armgen's forward_dynamics / linearize return nonzero (and leave their outputs
 * untouched) when a pivot of M is not positive; the harness has no status channel, so the wrappers
 * then write NaN, which the agreement check would flag.
 *
 * FD_jac: armgen has no separate "FD Jacobian" function; linearize() gives the continuous-time
 * state-space pair  A (2N x 2N) = [[0, I], [d qdd/d q, d qdd/d qd]]  and  B (2N x N) = [[0], [M^-1]]
 * into local arrays, and the wrapper copies the lower blocks out as the harness wants
 * [d qdd/d q | d qdd/d qd | M^-1], each N x N row-major (27 doubles copied, the 18 constant
 * zero/identity entries of A and 9 zeros of B are written by linearize and then not read).
 * gcc 12 -O3 does not inline linearize into this wrapper, so those stores and the copy are real.
 * "linearize_AB" (not a peer function; check_agreement.py ignores it) times linearize writing
 * A and B straight into the harness buffer, to show what the copy costs (1-2 ns of ~50 ns in
 * bench/results/peers-arm3.md).
 */
#include <math.h>
#include <string.h>

#include "peer_bench.h"
#include "sofyan3dof.h"

#define N SOFYAN3DOF_DOF

const char *const PEER_TOOL = "armgen";
const char *const PEER_MODEL = "arm3";
const int PEER_NDOF = N;

static void fill_nan(double *out, int n) {
  for (int i = 0; i < n; ++i) out[i] = NAN;
}

void armgen_arm3_M(const double *in, double *out) { sofyan3dof_mass_matrix(in, out); }

void armgen_arm3_G(const double *in, double *out) { sofyan3dof_gravity(in, out); }

void armgen_arm3_Cqd(const double *in, double *out) { sofyan3dof_coriolis(in, in + N, out); }

void armgen_arm3_nle(const double *in, double *out) {
  sofyan3dof_nonlinear_effects(in, in + N, out);
}

void armgen_arm3_ID(const double *in, double *out) {
  sofyan3dof_inverse_dynamics(in, in + N, in + 2 * N, out);
}

void armgen_arm3_FD(const double *in, double *out) {
  if (sofyan3dof_forward_dynamics(in, in + N, in + 2 * N, out) != 0) fill_nan(out, N);
}

void armgen_arm3_FD_jac(const double *in, double *out) {
  double A[4 * N * N], B[2 * N * N];
  if (sofyan3dof_linearize(in, in + N, in + 2 * N, A, B) != 0) {
    fill_nan(out, 3 * N * N);
    return;
  }
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) {
      out[i * N + j] = A[(N + i) * 2 * N + j];              /* d qdd / d q  */
      out[N * N + i * N + j] = A[(N + i) * 2 * N + N + j];  /* d qdd / d qd */
      out[2 * N * N + i * N + j] = B[(N + i) * N + j];      /* M^-1         */
    }
}

/* Not a peer function: linearize() into the harness buffer as [A (4N^2) | B (2N^2)], no copy. */
void armgen_arm3_linearize_AB(const double *in, double *out) {
  if (sofyan3dof_linearize(in, in + N, in + 2 * N, out, out + 4 * N * N) != 0)
    fill_nan(out, 6 * N * N);
}

const peer_entry PEER_FUNCS[] = {
    {"M", armgen_arm3_M, N, N * N},
    {"G", armgen_arm3_G, N, N},
    {"Cqd", armgen_arm3_Cqd, 2 * N, N},
    {"nle", armgen_arm3_nle, 2 * N, N},
    {"ID", armgen_arm3_ID, 3 * N, N},
    {"FD", armgen_arm3_FD, 3 * N, N},
    {"FD_jac", armgen_arm3_FD_jac, 3 * N, 3 * N * N},
    {"linearize_AB", armgen_arm3_linearize_AB, 3 * N, 6 * N * N},
};
const int PEER_NFUNCS = (int)(sizeof PEER_FUNCS / sizeof PEER_FUNCS[0]);
