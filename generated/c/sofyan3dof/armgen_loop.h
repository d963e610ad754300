// armgen_loop.h: the control loop of armgen's Arduino sketch (setup() and loop()), for any
// arm whose float header armgen emitted with the controller functions. Hand-written, not
// generated; the same file runs on the Uno and, unchanged, in `armgen-hil` (tools/hil),
// which builds the sketch for the ATmega328P and runs it in simavr against the simulated arm.
//
// Before including it, the sketch includes the arm's header and defines
//
//     ARMGEN_ARM              the header's prefix (e.g. sofyan3dof)
//     ARMGEN_DOF              joints (<NAME>_DOF)
//     ARMGEN_SAMPLE_PERIOD    control period in s (<NAME>_SAMPLE_PERIOD)
//     ARMGEN_GAIN_TABLE_SIZE  gain-table entries (<NAME>_GAIN_TABLE_SIZE)
//
// and afterwards defines the I/O boundary, which is all that differs between the board and
// the simulator:
//
//     static void read_joint_angles(float q[ARMGEN_DOF]);     // rad
//     static void write_torques(const float tau[ARMGEN_DOF]); // N·m
//
// Schedule: Timer1 in CTC mode raises an interrupt every ARMGEN_SAMPLE_PERIOD; loop() sleeps
// (idle mode) until it, then runs one tick: read the angles, estimate the velocities by
// differencing, advance the reference, u = G(q_ref) − K (x − x_ref), write the torques. A
// tick still running when the next interrupt comes is counted in armgen_overruns. Timer1 is
// taken, so PWM on pins 9 and 10 is not available (use 3, 5, 6, 11).
//
// Programs (compile-time):
//   default                 the pick-and-place waypoint task (section 3.2): hold waypoint 1
//                           for ARMGEN_HOLD_TIME, then a minimum-jerk move of ARMGEN_MOVE_TIME
//                           to each next waypoint and a hold, each tick with the gain of the
//                           gain-table entry nearest to q_ref; the last waypoint is held.
//   ARMGEN_STEP_JOINT = j   the step test (section 3.1): hold q* with joint j (1-based) at
//                           ARMGEN_STEP_TARGET rad (default 90°), with the header's gain K at
//                           q* (control_reference).
//   ARMGEN_PROGRAM = "file" a header that defines armgen_program_start() and
//                           armgen_control(x, u) (armgen-hil's excitation program).

#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#include <stdint.h>

#define ARMGEN_CAT2(a, b) a##_##b
#define ARMGEN_CAT(a, b) ARMGEN_CAT2(a, b)
#define ARMGEN_FN(f) ARMGEN_CAT(ARMGEN_ARM, f)

#ifndef ARMGEN_MOVE_TIME
#define ARMGEN_MOVE_TIME 1.5f
#endif
#ifndef ARMGEN_HOLD_TIME
#define ARMGEN_HOLD_TIME 1.5f
#endif

static void read_joint_angles(float q[ARMGEN_DOF]);
static void write_torques(const float tau[ARMGEN_DOF]);

static volatile uint8_t armgen_tick_due;
// Ticks that were still running when their successor's interrupt came.
__attribute__((used)) volatile uint16_t armgen_overruns;
// Ticks run since setup().
static uint32_t armgen_ticks;
static float armgen_previous_q[ARMGEN_DOF];

ISR(TIMER1_COMPA_vect) {
  if (armgen_tick_due) ++armgen_overruns;
  armgen_tick_due = 1;
}

// Timer1 in CTC mode at the sample period: the smallest prescaler whose count fits 16 bits.
static void armgen_start_timer(void) {
  static const uint16_t prescalers[5] = {1, 8, 64, 256, 1024};
  uint8_t select = 5;
  uint32_t counts = 0;
  for (uint8_t i = 0; i < 5; ++i) {
    counts = (uint32_t)((float)F_CPU / prescalers[i] * ARMGEN_SAMPLE_PERIOD + 0.5f);
    if (counts <= 65536UL) {
      select = i + 1;
      break;
    }
  }
  cli();
  TCCR1A = 0;
  TCCR1B = 0;
  TCNT1 = 0;
  OCR1A = (uint16_t)(counts - 1);
  TIFR1 = _BV(OCF1A);
  TIMSK1 = _BV(OCIE1A);
  TCCR1B = _BV(WGM12) | select;  // CS12:0 = 1..5 are the prescalers above
  sei();
}

#if defined(ARMGEN_PROGRAM)
// A program of the includer's (armgen-hil's excitation trajectory, tools/hil/firmware/
// armgen_excite.h): a header that defines armgen_program_start() and armgen_control().
#include ARMGEN_PROGRAM
#elif defined(ARMGEN_STEP_JOINT)
#ifndef ARMGEN_STEP_TARGET
#define ARMGEN_STEP_TARGET 1.5707964f
#endif
// The step test: a constant reference, so G(q_ref) is cached once (no trigonometry per tick).
static ARMGEN_FN(reference) armgen_reference;

static void armgen_program_start(void) {
  float x_ref[2 * ARMGEN_DOF];
  ARMGEN_FN(q_star)(x_ref);
  x_ref[ARMGEN_STEP_JOINT - 1] = ARMGEN_STEP_TARGET;
  for (int i = 0; i < ARMGEN_DOF; ++i) x_ref[ARMGEN_DOF + i] = 0.0f;
  ARMGEN_FN(set_reference)(&armgen_reference, x_ref);
}

static void armgen_control(const float x[2 * ARMGEN_DOF], float u[ARMGEN_DOF]) {
  ARMGEN_FN(control_reference)(&armgen_reference, x, u);
}
#else
// The waypoint task: the joint targets of the waypoints are the gain table's entries.
static const uint32_t ARMGEN_HOLD_TICKS =
    (uint32_t)(ARMGEN_HOLD_TIME / ARMGEN_SAMPLE_PERIOD + 0.5f);
static const uint32_t ARMGEN_SEGMENT_TICKS =
    (uint32_t)((ARMGEN_MOVE_TIME + ARMGEN_HOLD_TIME) / ARMGEN_SAMPLE_PERIOD + 0.5f);
static float armgen_gain[ARMGEN_DOF * 2 * ARMGEN_DOF];
static int armgen_gain_entry = -1;

static void armgen_program_start(void) {}

// x_ref = [q_ref; q̇_ref] at tick k: a minimum-jerk move a → b, s = 10τ³ − 15τ⁴ + 6τ⁵.
static void armgen_waypoint_reference(uint32_t k, float x_ref[2 * ARMGEN_DOF]) {
  float a[ARMGEN_DOF], b[ARMGEN_DOF];
  if (k < ARMGEN_HOLD_TICKS) {
    ARMGEN_FN(gain_table_q)(0, x_ref);
    for (int i = 0; i < ARMGEN_DOF; ++i) x_ref[ARMGEN_DOF + i] = 0.0f;
    return;
  }
  uint32_t segment = (k - ARMGEN_HOLD_TICKS) / ARMGEN_SEGMENT_TICKS + 1;
  if (segment > ARMGEN_GAIN_TABLE_SIZE - 1) segment = ARMGEN_GAIN_TABLE_SIZE - 1;
  const uint32_t into = k - ARMGEN_HOLD_TICKS - (segment - 1) * ARMGEN_SEGMENT_TICKS;
  ARMGEN_FN(gain_table_q)((int)segment - 1, a);
  ARMGEN_FN(gain_table_q)((int)segment, b);
  const float tau = (float)into * ARMGEN_SAMPLE_PERIOD / ARMGEN_MOVE_TIME;
  float s = tau, ds = 0.0f;
  if (s >= 1.0f) {
    s = 1.0f;
  } else {
    ds = 30.0f * s * s * (1.0f - s) * (1.0f - s) / ARMGEN_MOVE_TIME;
  }
  const float p = s * s * s * (10.0f - 15.0f * s + 6.0f * s * s);
  for (int i = 0; i < ARMGEN_DOF; ++i) {
    x_ref[i] = a[i] + (b[i] - a[i]) * p;
    x_ref[ARMGEN_DOF + i] = (b[i] - a[i]) * ds;
  }
}

static void armgen_control(const float x[2 * ARMGEN_DOF], float u[ARMGEN_DOF]) {
  float x_ref[2 * ARMGEN_DOF], g_ref[ARMGEN_DOF], q[ARMGEN_DOF];
  armgen_waypoint_reference(armgen_ticks, x_ref);
  // The gain of the table entry nearest to q_ref (the first of equals).
  int nearest = 0;
  float best = 0.0f;
  for (int e = 0; e < ARMGEN_GAIN_TABLE_SIZE; ++e) {
    ARMGEN_FN(gain_table_q)(e, q);
    float d = 0.0f;
    for (int i = 0; i < ARMGEN_DOF; ++i) d += (q[i] - x_ref[i]) * (q[i] - x_ref[i]);
    if (e == 0 || d < best) {
      best = d;
      nearest = e;
    }
  }
  if (nearest != armgen_gain_entry) {
    ARMGEN_FN(gain_table)(nearest, armgen_gain);
    armgen_gain_entry = nearest;
  }
  ARMGEN_FN(control_feedforward)(x_ref, g_ref);
  for (int i = 0; i < ARMGEN_DOF; ++i) {
    float feedback = 0.0f;
    for (int j = 0; j < 2 * ARMGEN_DOF; ++j)
      feedback += armgen_gain[i * 2 * ARMGEN_DOF + j] * (x[j] - x_ref[j]);
    u[i] = g_ref[i] - feedback;
  }
}
#endif

void setup() {
  armgen_program_start();
  read_joint_angles(armgen_previous_q);
  armgen_start_timer();
}

void loop() {
  // Sleep until the tick's interrupt (other interrupts, e.g. the core's millis timer, wake
  // the CPU too: loop() then simply runs again). Interrupts are enabled only in the
  // instruction before `sleep`, so the tick's interrupt cannot slip in between.
  set_sleep_mode(SLEEP_MODE_IDLE);
  cli();
  if (!armgen_tick_due) {
    sleep_enable();
    sei();
    sleep_cpu();
    sleep_disable();
  }
  sei();
  if (!armgen_tick_due) return;
  armgen_tick_due = 0;

  static const float rate = 1.0f / ARMGEN_SAMPLE_PERIOD;
  float x[2 * ARMGEN_DOF], u[ARMGEN_DOF];
  read_joint_angles(x);
  for (int i = 0; i < ARMGEN_DOF; ++i) {
    x[ARMGEN_DOF + i] = (x[i] - armgen_previous_q[i]) * rate;  // velocity by differencing
    armgen_previous_q[i] = x[i];
  }
  armgen_control(x, u);
  write_torques(u);
  ++armgen_ticks;
}
