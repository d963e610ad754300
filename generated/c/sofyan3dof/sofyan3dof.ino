// Example sketch for the arm of Sofyan et al. (models/sofyan3dof.ron) on an Arduino Uno.
//
// sofyan3dof.h beside this file is generated (float, header-only C99); regenerate it from
// the root of the armgen checkout with (one shell command):
/*
    cargo run --release -p arm-codegen --features cli --bin armgen -- emit models/sofyan3dof.ron \
        --c generated/c/sofyan3dof/sofyan3dof.h --real f32 \
        --functions gravity,mass_coriolis_gravity,forward_dynamics,inverse_kinematics,forward_kinematics,control_feedforward,control_tick,control_step
*/
// Every 10 ms the sketch reads the joint angles, estimates the velocities, and applies the
// LQR law baked into the header, u = G(q_ref) − K (x − x_ref), towards the operating point
// of the design. G(q_ref) is computed once by set_reference(), so a control tick has no
// trigonometry. The hardware I/O sits behind read_joint_angles() and write_torques():
// replace their bodies with your sensors and drivers.

#include "sofyan3dof.h"

static const unsigned long PERIOD_US = 10000UL;  // the period the gain is designed for

// Joint angles (rad) from three potentiometers on A0..A2: 0..1023 over -150..150 degrees.
static void read_joint_angles(float q[SOFYAN3DOF_DOF]) {
  const float counts_to_rad = 5.235988f / 1023.0f;  // 300 degrees of travel
  for (int i = 0; i < SOFYAN3DOF_DOF; ++i) {
    q[i] = (float)analogRead(A0 + i) * counts_to_rad - 2.617994f;
  }
}

// Joint torques (N·m) to three PWM motor drivers on pins 9..11: ±0.5 N·m full scale.
static void write_torques(const float tau[SOFYAN3DOF_DOF]) {
  static const int pins[SOFYAN3DOF_DOF] = {9, 10, 11};
  for (int i = 0; i < SOFYAN3DOF_DOF; ++i) {
    float duty = 127.5f + 255.0f * tau[i];
    if (duty < 0.0f) duty = 0.0f;
    if (duty > 255.0f) duty = 255.0f;
    analogWrite(pins[i], (int)duty);
  }
}

static sofyan3dof_reference reference;
static float previous_q[SOFYAN3DOF_DOF];

void setup() {
  Serial.begin(115200);
  // Hold the operating point of the design: q* with zero velocity.
  float x_ref[2 * SOFYAN3DOF_DOF];
  sofyan3dof_q_star(x_ref);  // copied from flash (PROGMEM) into x_ref[0..DOF)
  for (int i = 0; i < SOFYAN3DOF_DOF; ++i) x_ref[SOFYAN3DOF_DOF + i] = 0.0f;
  sofyan3dof_set_reference(&reference, x_ref);
  read_joint_angles(previous_q);
}

void loop() {
  static unsigned long next = 0;
  if ((long)(micros() - next) < 0) return;
  next += PERIOD_US;

  float x[2 * SOFYAN3DOF_DOF];
  float tau[SOFYAN3DOF_DOF];
  read_joint_angles(x);
  for (int i = 0; i < SOFYAN3DOF_DOF; ++i) {
    x[SOFYAN3DOF_DOF + i] = (x[i] - previous_q[i]) / SOFYAN3DOF_SAMPLE_PERIOD;  // velocity by differencing
    previous_q[i] = x[i];
  }
  sofyan3dof_control_reference(&reference, x, tau);
  write_torques(tau);
}
