// armgen_excite.h: armgen-hil's excitation program for armgen_loop.h (ARMGEN_PROGRAM). Each
// tick follows a periodic Fourier-series trajectory (Swevers et al.) per joint,
//
//   q_j(t) = q0_j + Σ_k ( a_jk sin(kωt) − b_jk cos(kωt) ) / (kω),
//   q̇_j(t) = Σ_k a_jk cos(kωt) + b_jk sin(kωt),
//   q̈_j(t) = −Σ_k kω ( a_jk sin(kωt) − b_jk cos(kωt) ),
//
// at t = k·ARMGEN_SAMPLE_PERIOD for tick k, and tracks it with the computed-torque law
//
//   τ = ID(q, q̇_ref, q̈_ref + Kp (q_ref − q) + Kd (q̇_ref − q̇))
//
// (the header's inverse dynamics at the measured angles; the reference velocity in the
// velocity-dependent terms — Coriolis and friction — so the differenced velocity enters only
// through Kd). The phase is an exact 32-bit fixed-point count: tick k is at k·PHASE_STEP of
// 2^32 per period, harmonic h at h times that (wrapping), so no float error grows with time.
//
// Generated beside it by armgen-hil: armgen_excite_trajectory.h, which defines
// ARMGEN_EXCITE_HARMONICS, ARMGEN_EXCITE_PHASE_STEP, ARMGEN_EXCITE_KP, ARMGEN_EXCITE_KD and the
// arrays armgen_excite_q0[DOF], armgen_excite_a[DOF·H], armgen_excite_b[DOF·H] (joint-major),
// armgen_excite_kw[H] (kω) and armgen_excite_inv_kw[H] (1/(kω)).
//
// What the tick measured and commanded is left in armgen_excite_report for the host, which
// reads it when the torques are out (doorbell 4): q measured, τ commanded, q_ref, q̇_ref,
// q̈_ref, DOF floats each.

#include <math.h>

#include "armgen_excite_trajectory.h"

extern "C" {
__attribute__((used)) volatile float armgen_excite_report[5 * ARMGEN_DOF];
}

static void armgen_program_start(void) {}

// q_ref, q̇_ref, q̈_ref at tick k.
static void armgen_excite_reference(uint32_t k, float q[ARMGEN_DOF], float qd[ARMGEN_DOF],
                                    float qdd[ARMGEN_DOF]) {
  const uint32_t phase = k * (uint32_t)ARMGEN_EXCITE_PHASE_STEP;
  for (int j = 0; j < ARMGEN_DOF; ++j) {
    q[j] = armgen_excite_q0[j];
    qd[j] = 0.0f;
    qdd[j] = 0.0f;
  }
  for (int h = 0; h < ARMGEN_EXCITE_HARMONICS; ++h) {
    // The harmonic's angle in [−π, π): 2π / 2^32 per count.
    const int32_t count = (int32_t)(phase * (uint32_t)(h + 1));
    const float theta = (float)count * 1.4629180792671596e-09f;
    const float s = sinf(theta), c = cosf(theta);
    for (int j = 0; j < ARMGEN_DOF; ++j) {
      const float a = armgen_excite_a[j * ARMGEN_EXCITE_HARMONICS + h];
      const float b = armgen_excite_b[j * ARMGEN_EXCITE_HARMONICS + h];
      const float p = a * s - b * c;
      q[j] += p * armgen_excite_inv_kw[h];
      qd[j] += a * c + b * s;
      qdd[j] -= p * armgen_excite_kw[h];
    }
  }
}

static void armgen_control(const float x[2 * ARMGEN_DOF], float u[ARMGEN_DOF]) {
  float q_ref[ARMGEN_DOF], qd_ref[ARMGEN_DOF], qdd_ref[ARMGEN_DOF], v[ARMGEN_DOF];
  armgen_excite_reference(armgen_ticks, q_ref, qd_ref, qdd_ref);
  for (int i = 0; i < ARMGEN_DOF; ++i) {
    v[i] = qdd_ref[i] + ARMGEN_EXCITE_KP * (q_ref[i] - x[i]) +
           ARMGEN_EXCITE_KD * (qd_ref[i] - x[ARMGEN_DOF + i]);
  }
  ARMGEN_FN(inverse_dynamics)(x, qd_ref, v, u);
  for (int i = 0; i < ARMGEN_DOF; ++i) {
    armgen_excite_report[i] = x[i];
    armgen_excite_report[ARMGEN_DOF + i] = u[i];
    armgen_excite_report[2 * ARMGEN_DOF + i] = q_ref[i];
    armgen_excite_report[3 * ARMGEN_DOF + i] = qd_ref[i];
    armgen_excite_report[4 * ARMGEN_DOF + i] = qdd_ref[i];
  }
}
