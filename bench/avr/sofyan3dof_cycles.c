/* Cycle counts of the paper's arm on the ATmega328P, with tools/avr-cycles, against
 * the full float header (every function; the Arduino header in generated/c/sofyan3dof holds
 * the same code for the functions it keeps):
 *   cargo run --release -p arm-codegen --features cli --bin armgen -- emit models/sofyan3dof.ron --c target/avr/sofyan3dof.h --real f32
 *   tools/avr-cycles/avr-cycles -O Os bench/avr/sofyan3dof_cycles.c -- -Itarget/avr
 * (tests/tests/it/avr_cycles.rs runs the same and asserts the budgets.)
 * States: the joint targets of the seven waypoints and the step test's start and end states,
 * swept in a loop (float timing depends on the data); min..max are reported. A label
 * "name <= N" is a budget (issue 5): the run fails when the largest count exceeds N. */
#include "avr_cycles.h"
#include "sofyan3dof.h"

#define STATES 10
static const float Q[STATES][3] = {
    {1.5707964f, -0.9569748f, 2.2041483f}, {1.5707964f, -1.8429149f, 2.1553774f},
    {-0.7419473f, -0.92206717f, 2.1237268f}, {-0.7419473f, -1.7506763f, 2.074189f},
    {-0.7599799f, -0.91023046f, 2.097188f}, {0.0f, -0.806905f, 1.8756812f},
    {0.0f, 0.0f, 1.5707964f}, {1.5707964f, 0.0f, 1.5707964f}, {0.0f, 1.5707964f, 1.5707964f},
    {0.0f, 0.0f, 0.3f}};
static const float P[7][3] = {{0.0f, 0.15f, 0.2f}, {0.0f, 0.15f, 0.05f}, {0.0f, 0.15f, 0.2f},
    {0.12f, -0.11f, 0.2f}, {0.12f, -0.11f, 0.049f}, {0.121f, -0.115f, 0.2f}, {0.2f, 0.0f, 0.2f}};

float q[3], qd[3], tau[3], out[9], out2[9], x[6], x_ref[6], u[3], p[3];
float gain[18], q_star[3], u_star[3], gain_table[18 * SOFYAN3DOF_GAIN_TABLE_SIZE],
    gain_table_q[3 * SOFYAN3DOF_GAIN_TABLE_SIZE];
sofyan3dof_reference ref;

int main(void)
{
    int s, i, status = 0;
    for (s = 0; s < STATES; ++s) {
        for (i = 0; i < 3; ++i) {
            q[i] = Q[s][i];
            qd[i] = 0.3f - 0.2f * (float)i;
            tau[i] = 0.1f * (float)(i + 1);
            x[i] = Q[s][i] + 0.01f;
            x[3 + i] = qd[i];
            x_ref[i] = Q[s][i];
            x_ref[3 + i] = 0.0f;
        }
        CYC_MEASURE("gravity <= 4500", sofyan3dof_gravity(q, out));
        CYC_MEASURE("mass_matrix", sofyan3dof_mass_matrix(q, out));
        CYC_MEASURE("coriolis", sofyan3dof_coriolis(q, qd, out));
        CYC_MEASURE("mass_matrix + coriolis + gravity (three calls)",
                    sofyan3dof_mass_matrix(q, out); sofyan3dof_coriolis(q, qd, out2);
                    sofyan3dof_gravity(q, tau));
        CYC_MEASURE("mass_coriolis_gravity <= 16000",
                    sofyan3dof_mass_coriolis_gravity(q, qd, out, out2, tau));
        CYC_MEASURE("forward_dynamics", status |= sofyan3dof_forward_dynamics(q, qd, tau, out));
        CYC_MEASURE("control_step <= 9000", sofyan3dof_control_step(x, x_ref, u));
        CYC_MEASURE("set_reference", sofyan3dof_set_reference(&ref, x_ref));
        CYC_MEASURE("control tick after set_reference <= 4000",
                    sofyan3dof_control_reference(&ref, x, u));
    }
    for (s = 0; s < 7; ++s) {
        for (i = 0; i < 3; ++i) p[i] = P[s][i];
        CYC_MEASURE("inverse_kinematics <= 12000", status |= sofyan3dof_inverse_kinematics(p, out));
    }
    /* The tables live in flash (PROGMEM): copy each out, and print it so that the test can
     * compare what the AVR reads with the Rust constants. */
    CYC_MEASURE("gain (copy from flash)", sofyan3dof_gain(gain));
    sofyan3dof_q_star(q_star);
    sofyan3dof_u_star(u_star);
    for (s = 0; s < SOFYAN3DOF_GAIN_TABLE_SIZE; ++s) {
        CYC_MEASURE("gain_table (copy from flash)", sofyan3dof_gain_table(s, gain_table + 18 * s));
        sofyan3dof_gain_table_q(s, gain_table_q + 3 * s);
    }
    CYC_PRINT("gain", gain, 18);
    CYC_PRINT("q_star", q_star, 3);
    CYC_PRINT("u_star", u_star, 3);
    /* (the runner prints at most 100 entries per array: one line per table entry) */
    CYC_PRINT("gain_table0", gain_table, 18);
    CYC_PRINT("gain_table1", gain_table + 18, 18);
    CYC_PRINT("gain_table2", gain_table + 36, 18);
    CYC_PRINT("gain_table3", gain_table + 54, 18);
    CYC_PRINT("gain_table4", gain_table + 72, 18);
    CYC_PRINT("gain_table5", gain_table + 90, 18);
    CYC_PRINT("gain_table6", gain_table + 108, 18);
    CYC_PRINT("gain_table_q", gain_table_q, 3 * SOFYAN3DOF_GAIN_TABLE_SIZE);
    return status;
}
