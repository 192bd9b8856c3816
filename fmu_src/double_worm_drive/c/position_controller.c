/* PositionController: the rotary table's position controller and torque-distribution law on fmi2_slave.
 *
 * A line-for-line port of double_worm_drive/controller.py and of the pythonfmu slave
 * (slaves/PositionController.py): same names, same operation order, so that with -ffp-contract=off the
 * results are bit-identical to the Python FMU.  Python's min/max and the encoder's rounding come from
 * twin_math.h; truthiness is spelled out (`!= 0.0`).
 *
 * The variables (pc_values, pc_variables, PC_GUID) are generated from controller_interface.py into
 * position_controller_variables.h by harness/cosim/native_build.py; the table's checks already refuse
 * out-of-range parameters and non-finite inputs when they are set.
 */
#include <math.h>
#include <string.h>

#include "fmi2_slave.h"
#include "position_controller_variables.h"
#include "twin_math.h" /* py_min, py_max, quantize, TWIN_TWO_PI: the rules every C twin shares */

/* Discrete PID (Tustin) with saturation and clamping or back-calculation anti-windup (controller.PID). */
typedef struct {
    double kp, ki, kd, dt, u_max, k_ff, a, b, tracking_time;
    int antiwindup;
    double d, e_prev, s; /* filtered derivative, previous error, integrator [output units] */
} pc_pid;

typedef struct {
    pc_values values; /* first member: the generated table's offsets are relative to it */
    int kind;         /* controller.kind: 0, 1 the baselines (Controller.kind), 2 the industrial servo */
    double kv;
    pc_pid pid, sync;
    int has_last_motor; /* Controller.last_motor is not None */
    double last_motor;
    industrial_servo servo; /* kind 2 (control/axis.py IndustrialAxis) */
} pc_data;


static void pid_reset(pc_pid *p) { p->d = p->e_prev = p->s = 0.0; }

static void pid_init(pc_pid *p, double kp, double ki, double kd, double tf, double dt, double u_max, int antiwindup,
                     double k_ff) {
    double ti, td;
    p->kp = kp, p->ki = ki, p->kd = kd, p->dt = dt, p->u_max = u_max, p->k_ff = k_ff;
    p->antiwindup = antiwindup;
    p->a = (2 * tf - dt) / (2 * tf + dt);
    p->b = 2 * kd / (2 * tf + dt);
    ti = (ki != 0.0 && kp != 0.0) ? kp / ki : 1.0;
    td = (kp != 0.0 && kd != 0.0) ? kd / kp : 0.0;
    p->tracking_time = td != 0.0 ? sqrt(ti * td) : ti;
    pid_reset(p);
}

static double pid_raw(const pc_pid *p, double e, double v_ref) {
    double d = p->kd != 0.0 ? p->a * p->d + p->b * (e - p->e_prev) : 0.0;
    double u = p->kp * e + d + p->k_ff * v_ref;
    if (p->ki != 0.0) u += p->s + 0.5 * p->ki * p->dt * e;
    return u;
}

static double pid_update(pc_pid *p, double e, double v_ref) {
    double u = pid_raw(p, e, v_ref);
    double u_sat = py_min(p->u_max, py_max(-p->u_max, u));
    if (p->kd != 0.0) p->d = p->a * p->d + p->b * (e - p->e_prev);
    p->e_prev = e;
    if (p->ki != 0.0) {
        if (p->antiwindup == 0) {
            if (!(u_sat != u && e * u > 0)) p->s += p->ki * p->dt * e;
        } else {
            double e_i = e + (u_sat - u) / (p->ki * p->tracking_time);
            p->s += p->ki * p->dt * e_i;
        }
    }
    return u_sat;
}

/* Controller.update: kind 0 PID on the position error, kind 1 P position loop around a PI velocity loop. */
static double controller_update(pc_data *m, double e, double v_ref, double motor) {
    double u;
    if (m->kind == 0) {
        u = pid_update(&m->pid, e, v_ref);
    } else {
        double speed = m->has_last_motor ? (motor - m->last_motor) / m->pid.dt : 0.0;
        u = pid_update(&m->pid, m->kv * e + v_ref - speed, 0.0);
    }
    m->last_motor = motor;
    m->has_last_motor = 1;
    return u;
}

/* Law.update: torque distribution u -> (T_A, T_B). */
static void law_update(pc_data *m, double u, double direction, double phi_a, double phi_b, double *ta, double *tb) {
    const pc_values *v = &m->values;
    double d = 0.0;
    if (v->law_kind == 3) {
        int counts = v->encoder_motorCounts;
        double rel = (quantize(phi_a, counts) - quantize(phi_b, counts)) / v->drive_totalRatio;
        d = pid_update(&m->sync, -rel, 0.0);
    }
    if (v->law_kind == 0) {
        *ta = u, *tb = 0.0;
    } else if (v->law_kind == 1) {
        double drag = direction * v->law_dragTorque;
        *ta = py_max(u, 0.0) + v->law_holdTorque + drag;
        *tb = py_min(u, 0.0) - v->law_holdTorque + drag;
    } else if (v->law_kind == 2) {
        double bias = v->law_biasTorque, fade = v->law_fadeTorque;
        double t_b = fade <= 0 ? bias : bias * py_max(0.0, 1.0 - fabs(u) / fade);
        *ta = 0.5 * u + t_b, *tb = 0.5 * u - t_b;
    } else {
        double common = 0.5 * u + direction * v->law_dragTorque;
        *ta = common + d + v->law_holdTorque, *tb = common - d - v->law_holdTorque;
    }
}

static double direction_of(double v_ref, double fade_speed) {
    if (fade_speed > 0) return py_max(-1.0, py_min(1.0, v_ref / fade_speed));
    return fabs(v_ref) < 1e-9 ? 0.0 : (v_ref > 0 ? 1.0 : -1.0);
}

static void reference(int source, double t, double angle_in, double speed_in, double amplitude, double frequency,
                      double start, double *angle, double *speed) {
    if (source == 0) {
        *angle = angle_in, *speed = speed_in;
    } else if (source == 1) {
        double w = TWIN_TWO_PI * frequency, tau = t - start;
        if (tau < 0) *angle = 0.0, *speed = 0.0;
        else *angle = amplitude * sin(w * tau), *speed = amplitude * w * cos(w * tau);
    } else {
        *angle = t >= start ? amplitude : 0.0, *speed = 0.0;
    }
}

/* The parameter a setting's message names (pc_setting_names, generated from controller_interface). */
static const char *setting_parameter(const char *setting) {
    size_t i;
    for (i = 0; i < sizeof pc_setting_names / sizeof pc_setting_names[0]; i++)
        if (strcmp(pc_setting_names[i][0], setting) == 0) return pc_setting_names[i][1];
    return setting;
}

/* control/axis.py IndustrialAxis: the servo from the parameters, refused as ServoSettings.validate refuses. */
static fmi2Status initialize_servo(fs_instance *fi, pc_data *m) {
    servo_settings settings;
    char allowed[160];
    const char *bad;
    pc_servo_settings(&m->values, &settings);
    if ((bad = servo_check(&settings, allowed, sizeof allowed)) != NULL || servo_init(&m->servo, &settings) != 0) {
        fs_log(fi, fmi2Error, "invalid parameters: servo setting %s is out of range; allowed: %s",
               bad ? setting_parameter(bad) : "servo.ipoCycles", bad ? allowed : "the servo's buffers");
        return fmi2Error;
    }
    return fmi2OK;
}

/* PositionController._ensure (control/axis.py axis_for): build the controller from the (checked) parameters. */
static fmi2Status initialize(fs_instance *fi) {
    pc_data *m = (pc_data *)fi->data;
    const pc_values *v = &m->values;
    double dt = v->controller_sampleTime, umax = v->controller_torqueLimit;
    int aw = v->controller_antiwindup;
    m->kind = v->controller_kind;
    if (m->kind == 2) return initialize_servo(fi, m);
    if (m->kind == 0) {
        pid_init(&m->pid, v->pid_kp, v->pid_ki, v->pid_kd, v->pid_tf, dt, umax, aw, v->pid_kff);
        m->kv = 0.0;
    } else {
        pid_init(&m->pid, v->cascade_kpv, v->cascade_kiv, 0.0, 1e-3, dt, umax, aw, 0.0);
        m->kv = v->cascade_kv;
    }
    pid_init(&m->sync, v->sync_kp, v->sync_ki, v->sync_kd, v->sync_tf, dt, umax, 0, 0.0);
    m->has_last_motor = 0;
    m->last_motor = 0.0;
    return fmi2OK;
}

/* control/axis.py IndustrialAxis.step: one servo clock, the IPO set point from the reference at t. */
static fmi2Status step_servo(fs_instance *fi, pc_data *m, double t) {
    pc_values *v = &m->values;
    double ref, v_ref, ta, tb;
    char a[TWIN_NUMBER_CHARS], b[TWIN_NUMBER_CHARS], c[TWIN_NUMBER_CHARS];
    reference(v->reference_source, t, v->reference_angle, v->reference_speed, v->reference_amplitude,
              v->reference_frequency, v->reference_startTime, &ref, &v_ref);
    servo_step(&m->servo, ref, v_ref, v->motorA_angle, v->motorB_angle, v->table_angle, &ta, &tb);
    if (!isfinite(ta) || !isfinite(tb) || !isfinite(m->servo.reference) || !isfinite(m->servo.error)) {
        fs_log(fi, fmi2Error, "doStep at t = %s s: the servo computed a non-finite value (torques %s, %s N.m): an "
               "input or parameter is beyond its physical range", number_text(a, t), number_text(b, ta),
               number_text(c, tb));
        return fmi2Error;
    }
    v->motorA_torque = ta;
    v->motorB_torque = tb;
    v->controller_u = ta + tb;
    v->controller_reference = m->servo.reference;
    v->controller_error = m->servo.error;
    return fmi2OK;
}

/* PositionController.do_step and _evaluate: sample the inputs at t, publish the torques for t + h. */
static fmi2Status step(fs_instance *fi, fmi2Real t, fmi2Real h) {
    pc_data *m = (pc_data *)fi->data;
    pc_values *v = &m->values;
    double dt = v->controller_sampleTime, n = v->drive_totalRatio, motor, measured, ref, v_ref, e, u, ta, tb;
    int counts = v->encoder_motorCounts;
    char a[TWIN_NUMBER_CHARS], b[TWIN_NUMBER_CHARS], c[TWIN_NUMBER_CHARS], c2[TWIN_NUMBER_CHARS];
    if (!(fabs(h - dt) <= 1e-9 * dt)) {
        fs_log(fi, fmi2Error, "doStep at t = %s s: communication step %s s differs from controller.sampleTime = %s s "
               "(the controller is discretised at its sample time)", number_text(a, t), number_text(b, h),
               number_text(c, dt));
        return fmi2Error;
    }
    if (m->kind == 2) return step_servo(fi, m, t);
    motor = quantize(v->motorA_angle, counts);
    if (v->feedback_motors == 2) motor = 0.5 * (motor + quantize(v->motorB_angle, counts));
    motor /= n;
    measured = v->feedback_loop == 0 ? motor : quantize(v->table_angle, v->encoder_tableCounts);
    reference(v->reference_source, t, v->reference_angle, v->reference_speed, v->reference_amplitude,
              v->reference_frequency, v->reference_startTime, &ref, &v_ref);
    e = ref - measured;
    u = controller_update(m, e, v_ref, motor);
    law_update(m, u, direction_of(v_ref, v->law_fadeSpeed), v->motorA_angle, v->motorB_angle, &ta, &tb);
    if (!isfinite(measured) || !isfinite(ref) || !isfinite(e) || !isfinite(u) || !isfinite(ta) || !isfinite(tb)) {
        /* finite inputs and parameters whose combination overflows (an angle of 1e308 quantised, a ratio of
         * 5e-324): refuse the step; the plumbing restores the state of its start */
        fs_log(fi, fmi2Error, "doStep at t = %s s: the controller computed a non-finite value (measured angle "
               "%s rad, error %s rad, torque demand %s N.m): an input or parameter is beyond its physical range",
               number_text(a, t), number_text(b, measured), number_text(c, e), number_text(c2, u));
        return fmi2Error;
    }
    v->motorA_torque = ta;
    v->motorB_torque = tb;
    v->controller_u = u;
    v->controller_reference = ref;
    v->controller_error = e;
    return fmi2OK;
}

/* A deserialized state of the industrial servo (parameters and inputs already checked by the plumbing): its
 * settings must be those of its parameters, bit for bit, and its ring-buffer heads inside their buffers. */
static fmi2Status check_state(fs_instance *fi, const void *data, fs_phase phase) {
    const pc_data *m = (const pc_data *)data;
    servo_settings settings;
    const char *bad = NULL;
    if (phase == FS_INSTANTIATED || phase == FS_INITIALIZATION || m->kind != 2) return fmi2OK;
    pc_servo_settings(&m->values, &settings);
    if (m->values.controller_kind != 2) bad = "its controller kind is not that of its parameters";
    else if (memcmp(&settings, &m->servo.s, sizeof settings) != 0)
        bad = "its servo settings are not those of its parameters";
    else if (m->servo.jerk_head < 0 || m->servo.jerk_head >= settings.jerk_cycles || m->servo.sym_head < 0 ||
             m->servo.sym_head > settings.symmetrisation_delay || m->servo.tick < 0)
        bad = "its buffer positions lie outside the servo's buffers";
    if (bad) {
        fs_log(fi, fmi2Error, "fmi2DeSerializeFMUstate: the state is not one this FMU wrote: %s", bad);
        return fmi2Error;
    }
    return fmi2OK;
}

const fs_model fs_model_definition = {
    PC_MODEL_IDENTIFIER, PC_GUID, pc_variables, sizeof pc_variables / sizeof pc_variables[0], sizeof(pc_data),
    initialize, step, check_state,
};
