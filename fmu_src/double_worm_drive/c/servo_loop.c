/* The harness's compiled inner loop: one IPO period of servo clocks around a plant FMU.
 *
 * It does, clock by clock, what harness.servo.loop._run_industrial does through fmpy (the reference
 * path, kept bit-identical by tests/harness/servo/test_compiled_loop.py): read the plant outputs, step
 * the industrial servo, apply the torques computed one clock earlier (one clock of computation delay),
 * record the row and call fmi2DoStep.  The plant is the FMU's own binary, called through its FMI
 * functions; only the Python per clock is gone.
 */
#include "fmi2Functions.h"
#include "industrial_servo.h"

/* Most Integer outputs a row records (the plant has 6). */
#define SERVO_LOOP_MAX_INTEGERS 64

typedef struct {
    fmi2Component component;
    fmi2GetRealTYPE *get_real;
    fmi2GetIntegerTYPE *get_integer;
    fmi2SetRealTYPE *set_real;
    fmi2DoStepTYPE *do_step;
    const fmi2ValueReference *real_outputs; /* the recorded Real outputs, in record order */
    int n_real_outputs;
    const fmi2ValueReference *integer_outputs; /* then the Integer outputs */
    int n_integer_outputs;
    const fmi2ValueReference *inputs; /* motorA.torque, motorB.torque, table.loadTorque */
    int motor_a, motor_b, table; /* indices of motorA.angle, motorB.angle, table.angle in real_outputs */
} servo_plant;

/* Run `steps` clocks from clock index k0 (time t0 + k h); the IPO set point is read at IPO clocks.
 * record: steps rows of [time, T_A, T_B, load, real outputs, integer outputs, reference, reference speed,
 * measured, u]; pending: the torques computed one clock earlier (in and out).  With `last`, the final
 * clock records its row without stepping (the row at the stop time).  Returns the number of clocks
 * done; fewer than `steps` when an FMI call failed, whose status goes to *status. */
int servo_loop_run(industrial_servo *m, const servo_plant *p, double t0, double h, long long k0, int steps,
                   int last, double ipo_angle, double ipo_speed, const double *load, double *pending,
                   double *record, int *status) {
    int width = 8 + p->n_real_outputs + p->n_integer_outputs, i, j;
    fmi2Real values[3];
    fmi2Integer integers[SERVO_LOOP_MAX_INTEGERS];
    *status = fmi2OK;
    for (i = 0; i < steps; i++) {
        double t = t0 + (double)(k0 + i) * h, ta, tb, *row = record + (long long)i * width;
        fmi2Status st = p->get_real(p->component, p->real_outputs, p->n_real_outputs, row + 4);
        if (st > fmi2Warning) { *status = st; return i; }
        if (p->n_integer_outputs) {
            st = p->get_integer(p->component, p->integer_outputs, p->n_integer_outputs, integers);
            if (st > fmi2Warning) { *status = st; return i; }
            for (j = 0; j < p->n_integer_outputs; j++) row[4 + p->n_real_outputs + j] = integers[j];
        }
        servo_step(m, ipo_angle, ipo_speed, row[4 + p->motor_a], row[4 + p->motor_b], row[4 + p->table], &ta, &tb);
        values[0] = pending[0], values[1] = pending[1], values[2] = load[i];
        pending[0] = ta, pending[1] = tb;
        st = p->set_real(p->component, p->inputs, 3, values);
        if (st > fmi2Warning) { *status = st; return i; }
        row[0] = t, row[1] = values[0], row[2] = values[1], row[3] = values[2];
        row += 4 + p->n_real_outputs + p->n_integer_outputs;
        row[0] = m->reference, row[1] = m->speed_reference, row[2] = m->reference - m->error;
        row[3] = values[0] + values[1];
        if (last && i == steps - 1) break;
        st = p->do_step(p->component, t, h, fmi2True);
        if (st > fmi2Warning) { *status = st; return i; }
    }
    return steps;
}
