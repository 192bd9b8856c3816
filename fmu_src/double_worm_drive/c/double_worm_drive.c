/* DoubleWormDrive: the double worm-gear anti-backlash rotary-table drive on fmi2_slave, in plain C.
 *
 * The native twin of the pythonfmu slave (slaves/DoubleWormDrive.py) with solver.kernel = 'compiled':
 *   - fmi2ExitInitializationMode (initialize) is DriveModel(values) in C: c/drive_setup.c validates
 *     the parameters with Python's messages, applies the preset, derives the constants, chooses the
 *     internal step (refusing one above RK4's stability limit), assembles the preloaded start state and
 *     computes energy_reference and signals.calculated_values;
 *   - fmi2DoStep (step) is DriveModel.advance: integrator.substeps (below, same arithmetic, Python's
 *     round-half-even) and the kernel's drive_advance, then DriveModel.outputs() with system.energy
 *     relative to energy_reference;
 *   - outputs and calculated parameters read in initialization mode are computed on demand from the
 *     parameters set so far, as the pythonfmu slave computes its model lazily.
 * Results are bit for bit those of the Python model (-ffp-contract=off, no fast-math, the same libm).
 *
 * The variable table (dwd_values, dwd_variables, DWD_GUID, the index maps) is generated into
 * double_worm_drive_variables.h by harness/cosim/native_plant.py; drive_constants.h, drive_parameters.h
 * and drive_setup_values.h by harness/fmu_build/kernel_headers.py and setup_headers.py.  The table carries no
 * ranges: the parameters are checked at fmi2ExitInitializationMode by drive_setup_validate, so that a
 * host gets Python's message (name, value, allowed range) and may set them in any order.  The plumbing
 * itself refuses non-finite Real values and non-finite inputs when they are set.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fmi2_slave.h"
#include "drive_setup.h"
#include "double_worm_drive_variables.h"

/* "invalid parameters: " and a message of drive_setup.c (fs_log shortens it to FS_MESSAGE_MAX). */
#define MESSAGE_CHARS (DRIVE_SETUP_MESSAGE_MAX + 32)

typedef struct {
    dwd_values values; /* first member: the generated table's offsets are relative to it */
    int ready;         /* the members below belong to the parameters in `values` */
    drive_constants k;
    double x[DRIVE_MAX_STATES], slip[DRIVE_MAX_SLIPS];
    double h, omega_max, energy_reference;
} dwd_data;

/* Python's round(x) for a finite x >= 0: nearest integer, ties to even (independent of the FPU mode). */
static double round_half_even(double x) {
    double r = floor(x), frac = x - r; /* exact */
    if (frac > 0.5 || (frac == 0.5 && fmod(r, 2.0) != 0.0)) r += 1.0;
    return r;
}

/* integrator.substeps: number and length of internal steps for a communication step.  0, or -1 if the
 * count is beyond integrator.MAX_SUBSTEPS (drive_constants.h). */
static int substeps(double h, double step, long *n_out, double *hh_out) {
    double q = step / h, n;
    if (!(q <= (double)MAX_SUBSTEPS)) return -1;
    n = round_half_even(q);
    if (n >= 1.0 && fabs(n * h - step) <= 1e-9 * step) {
        *n_out = (long)n, *hh_out = h;
        return 0;
    }
    n = ceil(q);
    if (n > (double)MAX_SUBSTEPS) return -1;
    *n_out = (long)n, *hh_out = step / n;
    return 0;
}

static void put_value(dwd_values *values, const fs_variable *v, double y) {
    char *p = (char *)values + v->offset;
    fmi2Integer i;
    fmi2Boolean b;
    switch (v->type) {
    case FS_REAL: memcpy(p, &y, sizeof y); break;
    case FS_INTEGER:
        /* only a Real in range converts (C99 6.3.1.4: anything else is undefined); the Integer outputs are
         * contact flags, so nothing else reaches here */
        i = y > -2147483649.0 && y < 2147483648.0 ? (fmi2Integer)y : 0;
        memcpy(p, &i, sizeof i);
        break;
    case FS_BOOLEAN:
        b = y != 0.0;
        memcpy(p, &b, sizeof b);
        break;
    default: break;
    }
}

/* DriveModel.outputs() at the current state for `inputs`, into the output variables.  The entries that
 * equations.outputs fills with the integer 0 (an absent chain's mesh and worm, a rigid worm stage) are 0. */
static int write_outputs(dwd_data *m, const double inputs[3]) {
    double y[DRIVE_N_VALUES];
    int status = outputs(&m->k, m->x, m->slip, inputs, y), c, i;
    static const int mesh[2][3] = {{DRIVE_OUT_MESH_A_FORCE, DRIVE_OUT_MESH_A_TE, DRIVE_OUT_MESH_A_CONTACT},
                                   {DRIVE_OUT_MESH_B_FORCE, DRIVE_OUT_MESH_B_TE, DRIVE_OUT_MESH_B_CONTACT}};
    static const int worm[2][3] = {
        {DRIVE_OUT_WORM_A_FORCE, DRIVE_OUT_WORM_A_FRICTION_FORCE, DRIVE_OUT_WORM_A_CONTACT},
        {DRIVE_OUT_WORM_B_FORCE, DRIVE_OUT_WORM_B_FRICTION_FORCE, DRIVE_OUT_WORM_B_CONTACT}};
    if (status != DRIVE_OK) return status;
    for (c = 0; c < 2; c++)
        for (i = 0; i < 3; i++) {
            if (c >= m->k.n_chains) y[mesh[c][i]] = 0.0;
            if (c >= m->k.n_chains || m->k.rigid) y[worm[c][i]] = 0.0;
        }
    y[DRIVE_OUT_SYSTEM_ENERGY] -= m->energy_reference;
    for (i = 0; i < DWD_N_OUTPUTS; i++)
        put_value(&m->values, &dwd_variables[DWD_FIRST_OUTPUT + i], y[dwd_output_index[i]]);
    return DRIVE_OK;
}

/* The text of the exception DriveModel.outputs() raises for a kernel status (compiled._raise_math_error). */
static const char *math_error(int status) {
    return status == DRIVE_DOMAIN_ERROR ? "math domain error" : "(34, 'Numerical result out of range')";
}

/* DriveModel(values), its outputs() and signals.calculated_values() from the parameters in m->values.
 * 0, or nonzero with the reason in msg (pythonfmu's text: "invalid parameters: " + Python's message). */
static int compute(dwd_data *m, char *msg, size_t n) {
    drive_parameters_values p;
    char why[DRIVE_SETUP_MESSAGE_MAX];
    double calc[DRIVE_N_CALCULATED];
    static const double rest[3] = {0.0, 0.0, 0.0}; /* DriveModel.inputs before the first step */
    int status = DRIVE_SETUP_OK, i;
    m->ready = 0;
    drive_setup_defaults(&p);
    for (i = 0; i < DWD_N_PARAMETERS && status == DRIVE_SETUP_OK; i++) {
        const fs_variable *v = &dwd_variables[DWD_FIRST_PARAMETER + i];
        const char *field = (const char *)&m->values + v->offset;
        static const int types[] = {DRIVE_VALUE_REAL, DRIVE_VALUE_INTEGER, DRIVE_VALUE_BOOLEAN, DRIVE_VALUE_STRING};
        fmi2Real r = 0.0;
        fmi2Integer k = 0; /* fmi2Boolean is an int too */
        if (v->type == FS_REAL) memcpy(&r, field, sizeof r);
        if (v->type == FS_INTEGER || v->type == FS_BOOLEAN) memcpy(&k, field, sizeof k);
        status = drive_setup_set_index(&p, i, types[v->type], r, k, v->type == FS_STRING ? field : NULL, why,
                                       sizeof why);
    }
    if (status == DRIVE_SETUP_OK)
        status = drive_setup(&p, &m->k, m->x, m->slip, &m->h, &m->omega_max, &m->energy_reference, why, sizeof why);
    if (status == DRIVE_SETUP_OK && strcmp(m->values.solver_kernel, "python") == 0) {
        snprintf(why, sizeof why, "parameter solver.kernel = 'python': this native FMU has only the compiled C "
                 "kernel; the Python kernel is in the pythonfmu build of DoubleWormDrive.fmu (python -m harness "
                 "build); allowed here: 'auto' or 'compiled'");
        status = DRIVE_SETUP_VALUE_ERROR;
    }
    if (status == DRIVE_SETUP_OK)
        status = drive_setup_calculated(&m->k, m->h, m->omega_max, calc, why, sizeof why);
    if (status == DRIVE_SETUP_OK && (status = write_outputs(m, rest)) != DRIVE_OK)
        snprintf(why, sizeof why, "%s", math_error(status));
    if (status != DRIVE_SETUP_OK) {
        snprintf(msg, n, "invalid parameters: %s", why);
        return status;
    }
    for (i = 0; i < DWD_N_CALCULATED; i++)
        if (dwd_calculated_index[i] >= 0)
            put_value(&m->values, &dwd_variables[DWD_FIRST_CALCULATED + i], calc[dwd_calculated_index[i]]);
    strcpy(m->values.solver_kernelInUse, "compiled");
    m->ready = 1;
    msg[0] = '\0';
    return 0;
}

/* A parameter changed (only possible before initialization ends): the derived members are stale. */
static fmi2Status dwd_parameter_set(fs_instance *fi, const fs_variable *v, const void *value) {
    (void)v, (void)value;
    ((dwd_data *)fi->data)->ready = 0;
    return fmi2OK;
}

/* Outputs and calculated parameters read in initialization mode: computed from the parameters set so far. */
static fmi2Status dwd_computed_get(fs_instance *fi, const fs_variable *v, void *value) {
    dwd_data *m = (dwd_data *)fi->data;
    char msg[MESSAGE_CHARS];
    (void)value;
    if (m->ready || fi->phase != FS_INITIALIZATION) return fmi2OK;
    if (compute(m, msg, sizeof msg) != 0) {
        fs_log(fi, fmi2Error, "%s (value reference %u) cannot be computed in initialization mode: %s", v->name,
               v->vr, msg);
        return fmi2Error;
    }
    return fmi2OK;
}

/* DoubleWormDrive.exit_initialization_mode: the model from the (checked) parameters. */
static fmi2Status initialize(fs_instance *fi) {
    char msg[MESSAGE_CHARS];
    if (compute((dwd_data *)fi->data, msg, sizeof msg) != 0) {
        fs_log(fi, fmi2Error, "fmi2ExitInitializationMode: %s", msg);
        return fmi2Error;
    }
    return fmi2OK;
}

/* DoubleWormDrive.do_step: set_inputs, advance, outputs.  On an error the plumbing restores the data. */
static fmi2Status step(fs_instance *fi, fmi2Real t, fmi2Real step_size) {
    static const char *const names[3] = {"motorA.torque", "motorB.torque", "table.loadTorque"};
    dwd_data *m = (dwd_data *)fi->data;
    const dwd_values *v = &m->values;
    const double inputs[3] = {v->motorA_torque, v->motorB_torque, v->table_loadTorque};
    char a[TWIN_NUMBER_CHARS], b[TWIN_NUMBER_CHARS], c[TWIN_NUMBER_CHARS];
    double hh;
    long n;
    int i, status;
    if (m->ready != 1 || !drive_constants_valid(&m->k)) { /* only a forged FMU state gets here */
        fs_log(fi, fmi2Error, "doStep at t = %s s refused: the model's data are not a set-up drive", number_text(a, t));
        return fmi2Error;
    }
    for (i = 0; i < 3; i++)
        if (!isfinite(inputs[i])) {
            fs_log(fi, fmi2Error, "doStep at t = %s s, step %s s: input %s = %s is not finite", number_text(a, t),
                   number_text(b, step_size), names[i], number_text(c, inputs[i]));
            return fmi2Error;
        }
    if (!(step_size > 0.0 && isfinite(step_size))) {
        fs_log(fi, fmi2Error, "doStep at t = %s s, step %s s: communication step size %s must be positive and finite",
               number_text(a, t), number_text(b, step_size), number_text(c, step_size));
        return fmi2Error;
    }
    if (substeps(m->h, step_size, &n, &hh) != 0) {
        char d[TWIN_NUMBER_CHARS], e[TWIN_NUMBER_CHARS];
        /* integrator.too_many_substeps_message, word for word */
        fs_log(fi, fmi2Error, "doStep at t = %s s, step %s s: communication step size %s s needs more than "
               "MAX_SUBSTEPS = %ld internal steps of %s s, the most one step may take; split it into steps of at "
               "most %s s", number_text(a, t), number_text(b, step_size), number_text(c, step_size), MAX_SUBSTEPS,
               number_text(d, m->h), number_text(e, (double)MAX_SUBSTEPS * m->h));
        return fmi2Error;
    }
    if ((status = drive_advance(&m->k, m->x, m->slip, inputs, hh, n)) != DRIVE_OK) {
        /* integrator.divergence_message, word for word */
        fs_log(fi, fmi2Error, "doStep at t = %s s, step %s s: state diverged within the step%s (internal step %.3e s; "
               "the stability limit of RK4 is about 2.8/omega_max = %.3e s); reduce solver.internalStep or set it "
               "to 0 for the automatic rule", number_text(a, t), number_text(b, step_size),
               status == DRIVE_UNBALANCED ? ": the energy rose above its start value plus the work of the inputs" : "",
               hh, RK4_STABILITY_LIMIT / m->omega_max);
        return fmi2Error;
    }
    if ((status = write_outputs(m, inputs)) != DRIVE_OK) {
        fs_log(fi, fmi2Error, "doStep at t = %s s, step %s s: %s", number_text(a, t), number_text(b, step_size),
               math_error(status));
        return fmi2Error;
    }
    return fmi2OK;
}

/* Is the Real variable i of the table (an output or a calculated parameter) finite in `values`? */
static int finite_real(const dwd_values *values, const fs_variable *v) {
    double y;
    if (v->type != FS_REAL) return 1;
    memcpy(&y, (const char *)values + v->offset, sizeof y);
    return isfinite(y);
}

/* A deserialized state (parameters and inputs already checked by the plumbing): everything else it restores
 * must be what this FMU could have written.  Before initialization ends the derived members may be stale
 * (ready 0) and are recomputed before use; once they are in use (ready 1), the constants, the internal step,
 * omega_max, energy_reference and the calculated parameters must equal, bit for bit, those the state's own
 * parameters give, and the dynamic state must be finite and bounded as after an accepted step. */
static fmi2Status check_state(fs_instance *fi, const void *data, fs_phase phase) {
    static const char *const where = "fmi2DeSerializeFMUstate";
    const dwd_data *s = (const dwd_data *)data;
    dwd_data *fresh;
    char msg[MESSAGE_CHARS];
    const char *bad = NULL;
    int i;
    if (s->ready != 0 && s->ready != 1) bad = "its set-up flag is neither 0 nor 1";
    else if (s->ready == 0 && phase != FS_INSTANTIATED && phase != FS_INITIALIZATION)
        bad = "it is past initialization but holds no set-up drive";
    if (!bad && s->ready == 1) {
        if (!(fresh = (dwd_data *)fi->alloc(1, sizeof *fresh))) {
            fs_log(fi, fmi2Error, "%s: out of memory", where);
            return fmi2Error;
        }
        memcpy(fresh, s, sizeof *fresh);
        if (compute(fresh, msg, sizeof msg) != 0) bad = "its parameters do not set up a drive";
        else if (memcmp(&fresh->k, &s->k, sizeof s->k) != 0) bad = "its drive constants are not those of its parameters";
        else if (memcmp(&fresh->h, &s->h, sizeof s->h) != 0 || memcmp(&fresh->omega_max, &s->omega_max, sizeof s->h) != 0)
            bad = "its internal step or omega_max is not that of its parameters";
        else if (memcmp(&fresh->energy_reference, &s->energy_reference, sizeof s->h) != 0)
            bad = "its energy_reference is not that of its parameters";
        else if (strcmp(s->values.solver_kernelInUse, "compiled") != 0) bad = "its solver.kernelInUse is not 'compiled'";
        for (i = 0; !bad && i < DWD_N_CALCULATED; i++) {
            const fs_variable *v = &dwd_variables[DWD_FIRST_CALCULATED + i];
            if (v->type != FS_STRING &&
                memcmp((const char *)&fresh->values + v->offset, (const char *)&s->values + v->offset,
                       v->type == FS_REAL ? sizeof(fmi2Real) : sizeof(fmi2Integer)) != 0)
                bad = "a calculated parameter is not that of its parameters";
        }
        for (i = 0; !bad && i < DRIVE_MAX_STATES; i++)
            if (!(fabs(s->x[i]) <= DIVERGENCE_BOUND)) bad = "a state entry is not finite or beyond DIVERGENCE_BOUND";
        for (i = 0; !bad && i < DRIVE_MAX_SLIPS; i++)
            if (!isfinite(s->slip[i])) bad = "a slip position is not finite";
        for (i = 0; !bad && i < DWD_N_OUTPUTS; i++)
            if (!finite_real(&s->values, &dwd_variables[DWD_FIRST_OUTPUT + i])) bad = "an output is not finite";
        fi->release(fresh);
    }
    if (bad) {
        fs_log(fi, fmi2Error, "%s: the state is not one this FMU wrote: %s", where, bad);
        return fmi2Error;
    }
    return fmi2OK;
}

const fs_model fs_model_definition = {
    DWD_MODEL_IDENTIFIER, DWD_GUID, dwd_variables, DWD_N_VARIABLES, sizeof(dwd_data), initialize, step, check_state,
};
