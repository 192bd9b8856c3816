/* drive_setup.h: native setup of the double worm-gear anti-backlash drive.
 *
 * drive_setup.c follows parameters.py (validate, ParamSpec.check),
 * presets.py, constants.py (drive_constants), linalg.py,
 * linearisation.py (stiffness_matrix, natural_frequencies), integrator.py
 * (automatic_step, stable_step_limit), assembly.py, model.py
 * (DriveModel.__init__) and signals.py (calculated_values) of the package
 * double_worm_drive line for line and must change with them.  It is what
 * a Python-free native FMU does at initialization; the stepping itself is
 * drive_kernel.c.  Results are bit for bit those of the Python functions,
 * and the error messages are the ones Python builds from the parameter
 * table (parameters.value_text, ParamSpec.rejection), byte for byte
 * (tests/double_worm_drive/test_claim_setup_equality.py).
 *
 * drive_setup_values.h (drive_value, drive_parameters_values, the
 * validation rules, the DRIVE_CALC_* indices) is generated from
 * parameters.PARAMETERS and signals.CALCULATED by harness/fmu_build/setup_headers.py,
 * drive_constants.h and drive_parameters.h by kernel_headers.py, at build
 * time into the build directory; never edit or commit them.
 *
 * Build: cc -std=c99 -O2 -ffp-contract=off -fno-fast-math together with
 * drive_kernel.c (drive_setup.c calls its mesh_phase, ste, gear_mesh,
 * worm_mesh, preload_force and energy), -lm.
 *
 * Conventions:
 *  - no global mutable state and no allocation: every buffer is the
 *    caller's; the functions are reentrant;
 *  - a function returning int returns a drive_setup_status: 0 is success,
 *    anything else an error whose text is written to (message, n);
 *  - (message, n) as snprintf: at most n - 1 bytes and a NUL are written,
 *    a longer message is truncated (n == 0: nothing is written, message may
 *    be NULL); on success message is set to "".  DRIVE_SETUP_MESSAGE_MAX
 *    bytes never truncate.  The text is the str() of the exception Python
 *    raises in the same situation (UTF-8).
 */
#ifndef DRIVE_SETUP_H
#define DRIVE_SETUP_H

#include <stddef.h>

#include "drive_kernel.h"
#include "drive_setup_values.h"

/* The exception Python raises in the same situation. */
enum drive_setup_status {
    DRIVE_SETUP_OK = 0,
    DRIVE_SETUP_VALUE_ERROR = 1,          /* ValueError: invalid or unknown parameter, RK4 stability limit,
                                             math domain error, math.ceil(nan) */
    DRIVE_SETUP_OVERFLOW_ERROR = 3,       /* OverflowError: float ** 2 out of range, math.ceil(inf) */
    DRIVE_SETUP_ZERO_DIVISION_ERROR = 4,  /* ZeroDivisionError: float division by zero */
    DRIVE_SETUP_UNSUPPORTED = 5           /* no Python counterpart (limits of this C code): a string longer
                                             than DRIVE_SETUP_STRING_MAX - 1 bytes, a bad index */
};

/* --- parameter values (parameters.py) ------------------------------------------ */

/* parameters.defaults(): every member of *p set to its default, typed as Python's default.  Returns 0. */
DRIVE_API int drive_setup_defaults(drive_parameters_values *p);

/* Index (DRIVE_PARAM_*) of the parameter with FMI name `name`, or -1. */
DRIVE_API int drive_setup_parameter_index(const char *name);

/* Store one value by FMI name, as `full[name] = value` in parameters.validate: no check here (that is
 * drive_setup_validate), except that an unknown name returns DRIVE_SETUP_VALUE_ERROR with
 * "unknown parameter 'name'" and a string of DRIVE_SETUP_STRING_MAX bytes or more
 * DRIVE_SETUP_UNSUPPORTED; *p is then unchanged.  The value keeps its type, its Python type `type`
 * (enum drive_value_type): `real` of a Real, `integer` of an Integer or a Boolean (0 is False, anything else
 * True), `string` of a String; the other two are ignored. */
DRIVE_API int drive_setup_set(drive_parameters_values *p, const char *name, int type, double real, int integer,
                              const char *string, char *message, size_t n);
/* The same by index (DRIVE_PARAM_*); an index outside [0, DRIVE_N_PARAMETERS) is DRIVE_SETUP_UNSUPPORTED. */
DRIVE_API int drive_setup_set_index(drive_parameters_values *p, int index, int type, double real, int integer,
                                    const char *string, char *message, size_t n);

/* parameters.validate: every ParamSpec.check in table order, then the cross-parameter rules.
 * 0, or DRIVE_SETUP_VALUE_ERROR with Python's message. */
DRIVE_API int drive_setup_validate(const drive_parameters_values *p, char *message, size_t n);

/* --- DriveModel.__init__ (model.py) --------------------------------------------- */

/* Everything DriveModel(values) computes at construction, assemble=True:
 *   validate; preset; constants.drive_constants -> *k (zeroed first);
 *   omega_max = linearisation.natural_frequencies(k)[-1];
 *   the RK4 stability check of solver.internalStep; h = solver.internalStep or
 *   integrator.automatic_step(omega_max);
 *   the start state: x[DRIVE_MAX_STATES] (the first drive_setup_n_states(k) entries are the state,
 *   the rest 0), slip[DRIVE_MAX_SLIPS] (the first 1 + k->n_chains entries, the rest 0): zero, or
 *   assembly.assemble(k) when assembly.needs_assembly(k);
 *   energy_reference = equations.energy(k, x, slip).
 * solver.kernel is only validated (the native FMU always steps with drive_kernel.c).
 * On an error the outputs are unspecified. */
DRIVE_API int drive_setup(const drive_parameters_values *p, drive_constants *k, double *x, double *slip,
                          double *h, double *omega_max, double *energy_reference, char *message, size_t n);

/* layout.StateLayout(k->n_chains, k->rigid).n_states, and the number of slip positions 1 + n_chains. */
DRIVE_API int drive_setup_n_states(const drive_constants *k);
DRIVE_API int drive_setup_n_slips(const drive_constants *k);

/* --- signals.calculated_values --------------------------------------------------- */

/* values[DRIVE_N_CALCULATED] in DRIVE_CALC_* order (drive_calculated_names) for the constants, the
 * internal step h and omega_max of drive_setup(); Booleans 0.0 / 1.0.  solver.kernelInUse (a String)
 * is the FMU's to report. */
DRIVE_API int drive_setup_calculated(const drive_constants *k, double h, double omega_max, double *values,
                                     char *message, size_t n);

/* --- messages ------------------------------------------------------------------ */

/* parameters.value_text(x) of a number: "%.17g", and "nan", "inf", "-inf", NUL terminated into out[n];
 * 32 bytes always suffice.  Returns the length of the full text. */
DRIVE_API size_t drive_setup_number_text(double x, char *out, size_t n);

/* Build checks for a loader: the tables this library was compiled with. */
DRIVE_API const char *drive_setup_values_signature(void);
DRIVE_API size_t drive_setup_values_size(void);

#endif /* DRIVE_SETUP_H */
