// armgen_hil_io.h: the simulator's side of the sketch's I/O boundary, for armgen-hil. The
// sketch includes it in place of its own read_joint_angles() and write_torques() when built
// with ARMGEN_HIL defined; nothing else of the sketch changes.
//
// The exchange is memory-mapped: two arrays in RAM, which armgen-hil finds by their symbols
// in the ELF and reads and writes directly in the simulated chip's memory, and a doorbell,
// GPIOR0 (a general-purpose I/O register nothing else uses), whose writes simavr reports to
// the host as they execute:
//
//   1  sample: the host writes the joint angles of the plant at this cycle into
//      armgen_hil_q before the next instruction (an ADC or encoder read, without its time)
//   2  the angles are copied: the control computation starts
//   3  the control computation ends
//   4  the torques are in armgen_hil_tau: the host applies them from this cycle on
//
// Why not the UART: at 115 200 Bd, 24 bytes of angles and torques take 2.1 ms of a 10 ms
// period, which would be the serial link's cost, not the sketch's; the board reads ADCs and
// writes PWM registers, which cost microseconds. The mailbox costs about as much as those.

#include <avr/io.h>

extern "C" {
__attribute__((used)) volatile float armgen_hil_q[ARMGEN_DOF];
__attribute__((used)) volatile float armgen_hil_tau[ARMGEN_DOF];
}

static void read_joint_angles(float q[ARMGEN_DOF]) {
  GPIOR0 = 1;
  for (int i = 0; i < ARMGEN_DOF; ++i) q[i] = armgen_hil_q[i];
  GPIOR0 = 2;
}

static void write_torques(const float tau[ARMGEN_DOF]) {
  GPIOR0 = 3;
  for (int i = 0; i < ARMGEN_DOF; ++i) armgen_hil_tau[i] = tau[i];
  GPIOR0 = 4;
}
