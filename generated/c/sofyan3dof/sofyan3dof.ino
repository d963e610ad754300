// Example sketch for the arm of Sofyan et al. (models/sofyan3dof.ron) on an Arduino Uno: the
// pick-and-place waypoint task of the paper, under the LQR gains armgen designed.
//
// sofyan3dof.h beside this file is generated (float, header-only C99); regenerate it from
// the root of the armgen checkout with (one shell command):
/*
    cargo run --release -p arm-codegen --features cli --bin armgen -- emit models/sofyan3dof.ron \
        --c generated/c/sofyan3dof/sofyan3dof.h --real f32 \
        --functions gravity,mass_coriolis_gravity,forward_dynamics,inverse_kinematics,forward_kinematics,control_feedforward,control_tick,control_step
*/
// armgen_loop.h beside it is the control loop (setup() and loop(): a Timer1 interrupt every
// 10 ms, the waypoint reference, velocity by differencing, u = G(q_ref) − K (x − x_ref) with
// the gain-table gain nearest to q_ref). The hardware I/O is read_joint_angles() and
// write_torques() below: replace their bodies with your sensors and drivers.
//
// Before flashing, `armgen-hil models/sofyan3dof.ron --experiment waypoints` builds this very
// sketch with the simulator's I/O in place of the two functions below (ARMGEN_HIL) and runs
// it in simavr against the simulated arm (README, Firmware in the loop).

#include "sofyan3dof.h"

#define ARMGEN_ARM sofyan3dof
#define ARMGEN_DOF SOFYAN3DOF_DOF
#define ARMGEN_SAMPLE_PERIOD SOFYAN3DOF_SAMPLE_PERIOD
#define ARMGEN_GAIN_TABLE_SIZE SOFYAN3DOF_GAIN_TABLE_SIZE
#include "armgen_loop.h"

#ifdef ARMGEN_HIL
#include "armgen_hil_io.h"  // armgen-hil's I/O: a mailbox in RAM the simulator reads and writes
#else
// Joint angles (rad) from three potentiometers on A0..A2: 0..1023 over -150..150 degrees.
static void read_joint_angles(float q[SOFYAN3DOF_DOF]) {
  const float counts_to_rad = 5.235988f / 1023.0f;  // 300 degrees of travel
  for (int i = 0; i < SOFYAN3DOF_DOF; ++i) {
    q[i] = (float)analogRead(A0 + i) * counts_to_rad - 2.617994f;
  }
}

// Joint torques (N·m) to three PWM motor drivers on pins 3, 5 and 6 (Timer1, behind pins 9
// and 10, keeps the control period): ±0.5 N·m full scale.
static void write_torques(const float tau[SOFYAN3DOF_DOF]) {
  static const int pins[SOFYAN3DOF_DOF] = {3, 5, 6};
  for (int i = 0; i < SOFYAN3DOF_DOF; ++i) {
    float duty = 127.5f + 255.0f * tau[i];
    if (duty < 0.0f) duty = 0.0f;
    if (duty > 255.0f) duty = 255.0f;
    analogWrite(pins[i], (int)duty);
  }
}
#endif
