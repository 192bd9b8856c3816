/* The industrial servo axis: the C twin of double_worm_drive/control/ (filters.py, feedforward.py,
 * industrial.py).  The generated structs hold the fields of ServoSettings and FeedForward in their
 * dataclass order, so that harness/servo/compiled_servo.py passes the Python settings as one ctypes
 * Structure (its test compares sizeof and every field's offset with servo_layout()).
 */
#ifndef INDUSTRIAL_SERVO_H
#define INDUSTRIAL_SERVO_H

#include <stddef.h>

/* servo_settings, servo_feedforward, SERVO_MAX_CYCLES and SERVO_FLOAT_FIELDS: generated from the dataclasses
 * by harness/fmu_build/kernel_headers.py (servo_settings_header) into the build directory. */
#include "servo_settings.h"

/* filters.Biquad and filters.BiquadState */
typedef struct { double b0, b1, b2, a1, a2; } servo_biquad;
typedef struct { servo_biquad c; double s1, s2; } servo_biquad_state;

/* industrial.IndustrialServo: coefficients, then the state, then the telemetry of the last clock. */
typedef struct {
    servo_settings s;
    servo_biquad speed_filter, relative_filter, symmetrisation, current_filters[3];
    double lag, qec_decay, integral_gain, relative_integral_gain, backlash_step;
    long long tick;
    double jerk_angles[SERVO_MAX_CYCLES], jerk_speeds[SERVO_MAX_CYCLES];
    int jerk_head;
    double p0, v0, p1, v1;
    int started;
    double sym_delay[SERVO_MAX_CYCLES + 1];
    int sym_head;
    servo_biquad_state sym_state, speed_state, relative_state, filter_states[3];
    double last_motor, last_relative, integral, relative_integral;
    int direction;
    double qec, backlash_offset, torque_a, torque_b;
    double reference, speed_reference, error, speed_error, feedback_torque;
    int saturated, holding;
} industrial_servo;

/* ServoSettings.validate: NULL if the settings are valid, else the name of the first setting out of its range
 * ("feedforward.<name>" for the inverse model's constants), with the allowed range written into `allowed`. */
const char *servo_check(const servo_settings *s, char *allowed, size_t size);
/* 0 on success; else a ServoSettings.validate-style refusal (servo_check first). */
int servo_init(industrial_servo *m, const servo_settings *s);
void servo_reset(industrial_servo *m);
void servo_step(industrial_servo *m, double ipo_angle, double ipo_speed, double motor_a, double motor_b, double table,
                double *torque_a, double *torque_b);
/* sizeof(servo_settings), sizeof(industrial_servo), offsetof the feed-forward: for the ctypes layout test. */
void servo_layout(long long out[3]);

#endif
