/* drive_setup.c: native setup of the double worm-gear anti-backlash drive.
 *
 * This file follows parameters.py (validate, ParamSpec.check and
 * range_text), presets.py, constants.py (drive_constants), linalg.py,
 * linearisation.py (stiffness_matrix, natural_frequencies), integrator.py
 * (automatic_step, stable_step_limit), assembly.py, model.py
 * (DriveModel.__init__) and signals.py (calculated_values) of the
 * double_worm_drive package line for line and must change with them: same
 * function names (constants.drive_constants is drive_constants_of() here,
 * because drive_constants is the struct's type name), the same operation
 * order, the same messages.  The pure-Python model is the specification;
 * this translation reproduces it bit for bit
 * (tests/double_worm_drive/test_claim_setup_equality.py), with the rules
 * of drive_kernel.c:
 *
 *   - every expression keeps the Python evaluation order and nothing is
 *     factored out, reassociated or precomputed differently;
 *   - x ** 2 is float_pow2() (libm pow, as CPython's float ** calls it),
 *     math.sin/cos/tan/sqrt are the libm functions called one by one, abs
 *     is fabs, max(a, b) and min(a, b) are py_max() and py_min() (all in
 *     twin_math.h), sorted() is a stable ascending sort on <, math.ceil is
 *     ceil;
 *   - a Python exception is an int code holding the first error raised
 *     (Python stops there; the C code may compute on, but the first error
 *     is the one reported, with Python's exception text: report());
 *   - a Python / is fdiv() (ZeroDivisionError on a zero divisor), except
 *     where the divisor is a non-zero literal or a validated positive
 *     parameter, as in drive_kernel.c.
 *
 * A parameter value keeps its Python type (drive_value: float, int, bool or
 * str), which parameters.value_text prints in a message; in the arithmetic it
 * is a double.  That is exact where Python computes with ints instead (a
 * parameter given as a Python int) as long as the ints involved stay below
 * 2^53, which every validated Integer parameter does.  Messages are built
 * from the generated parameter table in the format of parameters.py
 * (ParamSpec.rejection, value_text: numbers as %.17g); they are the same
 * bytes as Python's, not an imitation of CPython's repr.  Known differences:
 *
 *   - sorted() of eigenvalues that include a NaN may order them unlike
 *     Python's timsort (the setup is then meaningless anyway);
 *   - sum() is Python 3.11's, left to right (as in drive_kernel.c's
 *     energy()); Python 3.12 compensates the rounding of float sums, so
 *     there the eigenvalue stopping rule, the back-substitution and what
 *     follows from them agree to about 1e-12 relative, not bit for bit;
 *   - Python ints are C ints here (drive_setup_set), and strings
 *     cannot hold a NUL character nor exceed DRIVE_SETUP_STRING_MAX - 1
 *     bytes (an FMI string cannot either).
 *
 * The assembly solve calls drive_kernel.c's derivatives() with equations.derivatives'
 * friction_override.
 */
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "drive_setup.h"

/* The calculated values written below come from signals.CALCULATED; a new or
 * removed one must be handled in drive_setup_calculated() as well. */
#if DRIVE_N_CALCULATED != 13
#error "signals.CALCULATED changed: update drive_setup_calculated() in drive_setup.c"
#endif

/* math.pi */
#define PI 3.141592653589793
/* --- Python's exceptions ------------------------------------------------------ */

/* A Python exception is an int code, the first one raised (twin_math.h's set_error): 0 none,
 * twin_math.h's TWIN_DOMAIN_ERROR and TWIN_OVERFLOW, and these; report() gives its type and text. */
enum setup_exception {
    ZERO_DIVISION = 16,  /* ZeroDivisionError("float division by zero") */
    SINGULAR,            /* ValueError("singular linear system") */
    CEIL_INFINITY,       /* OverflowError of math.ceil(inf) */
    CEIL_NAN             /* ValueError of math.ceil(nan) */
};

/* Does the exception `code` derive from ValueError? */
static int value_error(int code)
{
    return code == TWIN_DOMAIN_ERROR || code == SINGULAR || code == CEIL_NAN;
}

/* math.ceil of a float: an int, so OverflowError for an infinity and
 * ValueError for NaN; the int is exact, so its float is ceil(x). */
static double math_ceil(double x, int *err)
{
    if (isinf(x))
        set_error(err, CEIL_INFINITY);
    else if (isnan(x))
        set_error(err, CEIL_NAN);
    return ceil(x);
}

/* a / b for floats: ZeroDivisionError on b == 0. */
static double fdiv(double a, double b, int *err)
{
    if (b == 0.0) {
        set_error(err, ZERO_DIVISION);
        return a * b;  /* never used: Python has raised */
    }
    return a / b;
}

/* --- messages: printf into the caller's buffer (message, n), numbers through number_text ------ */

/* Writes the message (truncated to n bytes, "" for a NULL format) and returns status. */
static int say(int status, char *message, size_t n, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 4, 5)))
#endif
    ;
static int say(int status, char *message, size_t n, const char *format, ...)
{
    va_list args;
    if (message == NULL || n == 0)
        return status;
    message[0] = '\0';
    if (format != NULL) {
        va_start(args, format);
        vsnprintf(message, n, format, args);
        va_end(args);
    }
    return status;
}

size_t drive_setup_number_text(double x, char *out, size_t n)
{
    char buf[TWIN_NUMBER_CHARS];
    return (size_t)snprintf(out, n, "%s", number_text(buf, x));
}

/* --- parameter values -------------------------------------------------------------- */

static const drive_value *value_at(const drive_parameters_values *p, int index)
{
    return (const drive_value *)((const char *)p + drive_parameter_rules[index].offset);
}

static drive_value *mutable_value_at(drive_parameters_values *p, int index)
{
    return (drive_value *)((char *)p + drive_parameter_rules[index].offset);
}

/* parameters.value_text(value) into buf; returns buf. */
#define VALUE_CHARS (DRIVE_SETUP_STRING_MAX + 2)
static const char *value_text(char buf[VALUE_CHARS], const drive_value *v)
{
    if (v->type == DRIVE_VALUE_REAL || v->type == DRIVE_VALUE_INTEGER)
        return number_text(buf, v->type == DRIVE_VALUE_REAL ? v->real : (double)v->integer);
    if (v->type == DRIVE_VALUE_BOOLEAN)
        return v->integer ? "true" : "false";
    snprintf(buf, VALUE_CHARS, "'%s'", v->string);
    return buf;
}

/* The value of a numeric parameter in arithmetic (validation refuses a string for one). */
static double num(const drive_value *v)
{
    return v->type == DRIVE_VALUE_REAL ? v->real : (double)v->integer;
}

/* int(value) of a validated Integer parameter */
static int py_int(const drive_value *v)
{
    return (int)trunc(num(v));
}

int drive_setup_defaults(drive_parameters_values *p)
{
    int i;
    memset(p, 0, sizeof *p);
    for (i = 0; i < DRIVE_N_PARAMETERS; ++i) {
        const drive_parameter *spec = &drive_parameters[i];
        drive_value *v = mutable_value_at(p, i);
        v->type = drive_parameter_rules[i].default_type;
        if (v->type == DRIVE_VALUE_REAL)
            v->real = spec->default_value;
        else if (v->type == DRIVE_VALUE_STRING)
            strcpy(v->string, spec->default_string);  /* setup_headers.py checks the length */
        else
            v->integer = (int)spec->default_value;
    }
    return DRIVE_SETUP_OK;
}

int drive_setup_parameter_index(const char *name)
{
    int i;
    if (name == NULL)
        return -1;
    for (i = 0; i < DRIVE_N_PARAMETERS; ++i)
        if (strcmp(drive_parameters[i].name, name) == 0)
            return i;
    return -1;
}

int drive_setup_set_index(drive_parameters_values *p, int index, int type, double real, int integer,
                          const char *string, char *message, size_t n)
{
    drive_value *v;
    if (index < 0 || index >= DRIVE_N_PARAMETERS)
        return say(DRIVE_SETUP_UNSUPPORTED, message, n, "parameter index %d is not a parameter of this drive", index);
    if (type == DRIVE_VALUE_STRING && string == NULL)
        return say(DRIVE_SETUP_UNSUPPORTED, message, n, "parameter %s: a NULL string", drive_parameters[index].name);
    if (type == DRIVE_VALUE_STRING && strlen(string) >= DRIVE_SETUP_STRING_MAX)
        return say(DRIVE_SETUP_UNSUPPORTED, message, n, "parameter %s: a string of %lu bytes; the native setup holds "
                   "at most %d", drive_parameters[index].name, (unsigned long)strlen(string),
                   DRIVE_SETUP_STRING_MAX - 1);
    say(DRIVE_SETUP_OK, message, n, NULL);
    v = mutable_value_at(p, index);
    memset(v, 0, sizeof *v);
    v->type = type;
    v->real = real;
    v->integer = type == DRIVE_VALUE_BOOLEAN ? integer != 0 : integer;
    if (type == DRIVE_VALUE_STRING)
        strcpy(v->string, string);
    return DRIVE_SETUP_OK;
}

/* parameters.validate: `if name not in SPECS: raise ValueError(f"unknown parameter {value_text(name)}")` */
static int index_of(const char *name, char *message, size_t n)
{
    int index = drive_setup_parameter_index(name);
    if (index < 0)
        say(DRIVE_SETUP_VALUE_ERROR, message, n, "unknown parameter '%s'", name != NULL ? name : "(NULL)");
    return index;
}

int drive_setup_set(drive_parameters_values *p, const char *name, int type, double real, int integer,
                    const char *string, char *message, size_t n)
{
    int index = index_of(name, message, n);
    return index < 0 ? DRIVE_SETUP_VALUE_ERROR
                     : drive_setup_set_index(p, index, type, real, integer, string, message, n);
}

/* --- parameters.py ------------------------------------------------------------------- */

static int is_kind(const drive_parameter *spec, const char *kind)
{
    return strcmp(spec->kind, kind) == 0;
}

/* `value in self.choices` */
static int in_choices(const drive_parameter_rule *rule, const drive_value *value, double v_int)
{
    int i;
    for (i = 0; i < rule->n_choices; ++i) {
        if (rule->choice_type == DRIVE_VALUE_STRING) {
            if (value != NULL && value->type == DRIVE_VALUE_STRING
                && strcmp(value->string, rule->choice_string[i]) == 0)
                return 1;
        } else if (value == NULL && v_int == (double)rule->choice_integer[i]) {
            return 1;
        }
    }
    return 0;
}

/* ParamSpec.check */
static int check(int index, const drive_value *value, char *message, size_t n)
{
    const drive_parameter *spec = &drive_parameters[index];
    const drive_parameter_rule *rule = &drive_parameter_rules[index];
    int ok;
    if (is_kind(spec, "String")) {
        ok = value->type == DRIVE_VALUE_STRING && (rule->n_choices == 0 || in_choices(rule, value, 0.0));
    } else if (is_kind(spec, "Boolean")) {
        ok = value->type == DRIVE_VALUE_BOOLEAN;
    } else {
        const double v = value->type == DRIVE_VALUE_STRING ? NAN : num(value);  /* numbers only */
        ok = isfinite(v);
        if (ok && is_kind(spec, "Integer"))
            ok = v == trunc(v);
        if (ok && rule->n_choices > 0)
            ok = in_choices(rule, NULL, trunc(v));  /* int(v) in self.choices */
        if (ok && spec->has_low)
            ok = spec->low_open ? v > spec->low : v >= spec->low;
        if (ok && spec->has_high)
            ok = spec->high_open ? v < spec->high : v <= spec->high;
    }
    if (!ok) {  /* ParamSpec.rejection */
        const char *space = spec->unit[0] != '\0' ? " " : "";
        char v[VALUE_CHARS];
        return say(DRIVE_SETUP_VALUE_ERROR, message, n, "parameter %s = %s%s%s is out of range; allowed: %s%s%s",
                   spec->name, value_text(v, value), space, spec->unit, spec->range_text, space, spec->unit);
    }
    return DRIVE_SETUP_OK;
}

int drive_setup_validate(const drive_parameters_values *p, char *message, size_t n)
{
    static const int at_least[2][2] = {
        {DRIVE_PARAM_WORM_STATIC_FRICTION_COEFFICIENT, DRIVE_PARAM_WORM_FRICTION_COEFFICIENT},
        {DRIVE_PARAM_TABLE_STATIC_TORQUE, DRIVE_PARAM_TABLE_COULOMB_TORQUE}};
    char a[VALUE_CHARS], b[VALUE_CHARS];
    int i, status;
    say(DRIVE_SETUP_OK, message, n, NULL);
    for (i = 0; i < DRIVE_N_PARAMETERS; ++i)
        if ((status = check(i, value_at(p, i), message, n)) != DRIVE_SETUP_OK)
            return status;
    /* every numeric value is a number now: a static friction may not be below its sliding one */
    for (i = 0; i < 2; ++i) {
        const int high = at_least[i][0], low = at_least[i][1];
        if (num(value_at(p, high)) < num(value_at(p, low)))
            return say(DRIVE_SETUP_VALUE_ERROR, message, n, "parameter %s = %s is below %s = %s; allowed: >= %s",
                       drive_parameters[high].name, value_text(a, value_at(p, high)), drive_parameters[low].name,
                       value_text(b, value_at(p, low)), drive_parameters[low].name);
    }
    if (p->worm_rigid.integer && num(&p->drive_mode) == 1.0 && num(&p->preload_assemblyForce) != 0.0) {
        return say(DRIVE_SETUP_VALUE_ERROR, message, n, "parameter preload.assemblyForce = %s needs the worm's axial "
                   "degree of freedom; allowed: 0 when worm.rigid is true", value_text(a, &p->preload_assemblyForce));
    }
    return DRIVE_SETUP_OK;
}

/* --- presets.py ------------------------------------------------------------------------ */

/* The dict a preset returns. */
typedef struct preset_values {
    double pinion_radius;
    double wheel_radius;
    double mean_stiffness;
    double stiffness_ratio;
    double ste_amplitudes[3];
} preset_values;

static void paper_preset(preset_values *pre, int *err)
{
    const double I1 = 3.255e-2, I2 = 46.101;
    const double r1 = 400.0 / 5128.0;
    const double m_e = 5.150;
    const double r2 = math_sqrt(I2 * (1.0 / m_e - r1 * r1 / I1), err);
    const double omega0 = 1393.466;
    const double k_m = m_e * float_pow2(omega0, err);
    pre->pinion_radius = r1;
    pre->wheel_radius = r2;
    pre->mean_stiffness = k_m;
    pre->stiffness_ratio = 0.1;
    pre->ste_amplitudes[0] = 1538.4e-6;
    pre->ste_amplitudes[1] = 0.0;
    pre->ste_amplitudes[2] = 0.0;
}

static void iso6336_mesh_stiffness(int z1, int z2, double face_width, double contact_ratio, double *k_mean,
                                   double *ratio, int *err)
{
    const double q = 0.04723 + 0.15551 / z1 + 0.25791 / z2;
    const double c_single = fdiv(0.8, q, err);  /* N/(mm.um) */
    const double c_mesh = c_single * (0.75 * contact_ratio + 0.25);
    const double k_mean_ = c_mesh * face_width * 1e3 * 1e6;  /* N/(mm.um) * mm -> N/um -> N/m */
    /* Rectangular wave: double-pair contact for a fraction (eps-1) of the mesh cycle. */
    const double frac_double = py_min(py_max(contact_ratio - 1.0, 0.0), 1.0);
    const double k_first_harmonic = (2.0 / PI) * c_single * math_sin(PI * frac_double, err);
    const double mean_wave = c_single * (1.0 + frac_double);
    *ratio = fdiv(k_first_harmonic, mean_wave, err);
    *k_mean = k_mean_;
}

static double contact_ratio(double module, int z1, int z2, double alpha, int *err)
{
    const double r1 = module * z1 / 2, r2 = module * z2 / 2;
    const double ra1 = r1 + module, ra2 = r2 + module;
    const double rb1 = r1 * math_cos(alpha, err), rb2 = r2 * math_cos(alpha, err);
    const double a = r1 + r2;
    double path, ra1_2, rb1_2, ra2_2, rb2_2, path1, path2;
    ra1_2 = float_pow2(ra1, err);
    rb1_2 = float_pow2(rb1, err);
    path1 = math_sqrt(ra1_2 - rb1_2, err);
    ra2_2 = float_pow2(ra2, err);
    rb2_2 = float_pow2(rb2, err);
    path2 = math_sqrt(ra2_2 - rb2_2, err);
    path = path1 + path2 - a * math_sin(alpha, err);
    return fdiv(path, PI * module * math_cos(alpha, err), err);
}

static void iso6336_preset(const drive_parameters_values *values, preset_values *pre, int *err)
{
    const double m = num(&values->gear_module);
    const int z1 = py_int(&values->gear_pinionTeeth), z2 = py_int(&values->gear_wheelTeeth);
    const double alpha = num(&values->gear_pressureAngle);
    const double eps = contact_ratio(m, z1, z2, alpha, err);
    double k_m, k_a;
    iso6336_mesh_stiffness(z1, z2, num(&values->gear_faceWidth), eps, &k_m, &k_a, err);
    pre->pinion_radius = m * z1 / 2 * math_cos(alpha, err);
    pre->wheel_radius = m * z2 / 2 * math_cos(alpha, err);
    pre->mean_stiffness = k_m;
    pre->stiffness_ratio = k_a;
    pre->ste_amplitudes[0] = 2e-6;
    pre->ste_amplitudes[1] = 0.8e-6;
    pre->ste_amplitudes[2] = 0.3e-6;
}

static void custom_preset(const drive_parameters_values *values, preset_values *pre)
{
    pre->pinion_radius = num(&values->custom_pinionRadius);
    pre->wheel_radius = num(&values->custom_wheelRadius);
    pre->mean_stiffness = num(&values->custom_meanStiffness);
    pre->stiffness_ratio = num(&values->custom_stiffnessRatio);
    pre->ste_amplitudes[0] = num(&values->custom_ste1_amplitude);
    pre->ste_amplitudes[1] = num(&values->custom_ste2_amplitude);
    pre->ste_amplitudes[2] = num(&values->custom_ste3_amplitude);
}

/* PRESETS[values["preset"]](values) */
static void presets(const drive_parameters_values *values, preset_values *pre, int *err)
{
    const char *name = values->preset.string;
    if (strcmp(name, "paper") == 0)
        paper_preset(pre, err);
    else if (strcmp(name, "iso6336") == 0)
        iso6336_preset(values, pre, err);
    else
        custom_preset(values, pre);  /* validate() admits only the three names */
}

/* --- elements.py: worm kinematics and efficiencies --------------------------------------- */

static double worm_lead(double wheel_radius, double ratio, int *err)
{
    return fdiv(wheel_radius, ratio, err);
}

static double worm_pitch_radius(double wheel_radius, double ratio, double lead_angle, int *err)
{
    const double lead = worm_lead(wheel_radius, ratio, err);
    return fdiv(lead, math_tan(lead_angle, err), err);
}

static void worm_efficiencies(double lead_angle, double mu, double normal_pressure_angle, double *eta_forward,
                              double *eta_back, int *err)
{
    const double ca = math_cos(normal_pressure_angle, err), tl = math_tan(lead_angle, err);
    double numerator, denominator;
    numerator = ca - mu * tl;
    denominator = ca + fdiv(mu, tl, err);
    *eta_forward = fdiv(numerator, denominator, err);
    numerator = ca - fdiv(mu, tl, err);
    denominator = ca + mu * tl;
    *eta_back = fdiv(numerator, denominator, err);
}

static int self_locking(double lead_angle, double mu_static, double normal_pressure_angle, int *err)
{
    const double tl = math_tan(lead_angle, err);
    return tl <= fdiv(mu_static, math_cos(normal_pressure_angle, err), err);
}

/* --- layout.py ------------------------------------------------------------------------------ */

/* chain_size, n_coords, n_states, chain_phi, chain_z, chain_pinion and position: drive_constants.h */

int drive_setup_n_states(const drive_constants *k)
{
    return n_states(k);
}

int drive_setup_n_slips(const drive_constants *k)
{
    return 1 + k->n_chains;
}

/* --- constants.py ---------------------------------------------------------------------------- */

/* constants.drive_constants(p) of validated values; *k is zeroed first. */
static void drive_constants_of(const drive_parameters_values *p, drive_constants *k, int *err)
{
    const drive_value *const ste_phases[3] = {&p->mesh_ste1_phase, &p->mesh_ste2_phase, &p->mesh_ste3_phase};
    preset_values pre;
    int mode, rigid, n_chains, preloaded, n, c, n_masses;
    double r1, r2, rho, k_m, k_n, i_w, r_wh, lam, alpha_n, a, r_w, rc, sl, inv_normal, mu_s, k_s, k_w, k_ax;
    double m_w, J_m, I_t, k_t, I_p, m_e, I_t_ref, m_ew, m_s, t1, t2, t3;

    memset(k, 0, sizeof *k);
    presets(p, &pre, err);
    mode = py_int(&p->drive_mode);
    rigid = p->worm_rigid.integer != 0;
    n_chains = mode == 1 ? 2 : 1;

    r1 = pre.pinion_radius;
    r2 = pre.wheel_radius;
    rho = fdiv(r2, r1, err);
    k_m = pre.mean_stiffness;
    k_n = pre.stiffness_ratio * k_m;
    /* ste_harmonics: (n + 1, amp, phase) of every non-zero amplitude */
    k->n_ste = 0;
    for (n = 0; n < 3; ++n) {
        const double amp = pre.ste_amplitudes[n];
        if (amp != 0.0) {
            k->ste_order[k->n_ste] = n + 1;
            k->ste_amplitude[k->n_ste] = amp;
            k->ste_phase[k->n_ste] = num(ste_phases[n]);
            k->n_ste++;
        }
    }

    i_w = num(&p->worm_ratio);
    r_wh = num(&p->worm_wheelRadius);
    lam = num(&p->worm_leadAngle);
    alpha_n = num(&p->worm_normalPressureAngle);
    a = worm_lead(r_wh, i_w, err);
    r_w = worm_pitch_radius(r_wh, i_w, lam, err);
    rc = r_w * math_cos(lam, err);
    sl = math_sin(lam, err);
    t1 = math_cos(alpha_n, err);
    inv_normal = fdiv(1.0, t1 * math_cos(lam, err), err);
    mu_s = num(&p->worm_staticFrictionCoefficient);
    k_s = num(&p->worm_frictionStiffness);
    k_w = num(&p->worm_meshStiffness);
    k_ax = num(&p->worm_axialStiffness);
    m_w = num(&p->worm_axialMass);
    J_m = num(&p->motor_inertia);
    preloaded = mode == 1 && !rigid;
    I_t = num(&p->table_inertia);
    k_t = num(&p->table_frictionStiffness);

    I_p = num(&p->gear_pinionInertia) + num(&p->worm_wheelInertia);
    if (rigid)
        I_p += J_m * float_pow2(i_w, err);
    t1 = fdiv(float_pow2(r1, err), I_p, err);
    t2 = fdiv(float_pow2(r2, err), I_t, err);
    m_e = fdiv(1.0, t1 + t2, err);
    /* mesh angle weights: the inertia-weighted (rigid-body) angle of the pinion/table pair */
    I_t_ref = fdiv(I_t, float_pow2(rho, err), err);
    t1 = fdiv(float_pow2(a, err), J_m, err);
    t2 = fdiv(1.0, m_w, err);
    t3 = fdiv(float_pow2(r_wh, err), I_p, err);
    m_ew = fdiv(1.0, t1 + t2 + t3, err);
    t1 = fdiv(float_pow2(rc, err), J_m, err);
    t2 = fdiv(float_pow2(sl, err), m_w, err);
    t3 = fdiv(float_pow2(sl * r_wh, err), I_p, err);
    m_s = fdiv(1.0, t1 + t2 + t3, err);
    n_masses = 0;
    k->masses[n_masses++] = I_t;
    for (c = 0; c < n_chains; ++c) {
        if (rigid) {
            k->masses[n_masses++] = I_p;
        } else {
            k->masses[n_masses++] = J_m;
            k->masses[n_masses++] = m_w;
            k->masses[n_masses++] = I_p;
        }
    }

    /* DriveConstants(...) keyword by keyword, in the order and the lines of constants.drive_constants */
    k->mode = mode, k->rigid = rigid, k->n_chains = n_chains;
    k->r1 = r1, k->r2 = r2, k->rho = rho, k->z1 = py_int(&p->gear_pinionTeeth), k->k_m = k_m, k->k_n = k_n;
    k->phi_k = num(&p->mesh_stiffnessPhase), k->b = num(&p->mesh_backlash);
    k->damping_in_gap = p->mesh_dampingInGap.integer != 0, k->energy_consistent = p->mesh_energyConsistent.integer != 0;
    k->i_w = i_w, k->r_wh = r_wh, k->lam = lam, k->alpha_n = alpha_n, k->a = a, k->r_w = r_w, k->rc = rc, k->sl = sl;
    k->inv_normal = inv_normal;
    k->mu = num(&p->worm_frictionCoefficient), k->mu_s = mu_s, k->v_st = num(&p->worm_stribeckVelocity), k->k_s = k_s;
    k->k_w = k_w, k->b_w = num(&p->worm_backlash), k->k_ax = k_ax, k->m_w = m_w, k->J_m = J_m;
    k->c_motor = num(&p->motor_viscousDamping);
    k->F0 = preloaded ? num(&p->preload_assemblyForce) : 0.0;
    k->k_p = preloaded ? num(&p->preload_stiffness) : 0.0;
    k->worm_friction = mu_s > 0.0 && !rigid;
    k->I_t = I_t, k->T_c = num(&p->table_coulombTorque), k->T_s = num(&p->table_staticTorque);
    k->w_st = num(&p->table_stribeckSpeed), k->c_tv = num(&p->table_viscousDamping), k->k_t = k_t;
    k->table_friction = num(&p->table_staticTorque) > 0.0;
    k->I_p = I_p, k->m_e = m_e, k->c_mesh = 2.0 * num(&p->mesh_dampingRatio) * math_sqrt(k_m * m_e, err);
    k->w1 = fdiv(I_p, I_p + I_t_ref, err), k->w2r = fdiv(I_t_ref, I_p + I_t_ref, err) * rho;
    k->c_w = 2.0 * num(&p->worm_meshDampingRatio) * math_sqrt(k_w * m_ew, err);
    k->c_ax = 2.0 * num(&p->worm_axialDampingRatio) * math_sqrt(k_ax * m_w, err);
    k->c_s = 2.0 * num(&p->worm_frictionDampingRatio) * math_sqrt(k_s * m_s, err);
    k->c_t = 2.0 * num(&p->table_frictionDampingRatio) * math_sqrt(k_t * I_t, err);
}

/* --- linalg.py ----------------------------------------------------------------------------- */

#define N_MAX DRIVE_MAX_COORDS

/* Solve a x = b (n <= N_MAX) by Gaussian elimination with partial pivoting;
 * ValueError("singular linear system") if a is numerically singular. */
static void solve(int n, const double a[N_MAX][N_MAX], const double *b, double *x, int *err)
{
    double m[N_MAX][N_MAX + 1], scale = 0.0, pivot, f, s;
    int i, j, col, piv, r, c, first = 1;
    for (i = 0; i < n; ++i) {
        for (j = 0; j < n; ++j)
            m[i][j] = a[i][j];
        m[i][n] = b[i];
    }
    /* max((abs(v) for row in a for v in row), default=0.0) or 1.0 */
    for (i = 0; i < n; ++i)
        for (j = 0; j < n; ++j) {
            const double v = fabs(a[i][j]);
            if (first || v > scale)
                scale = v;
            first = 0;
        }
    if (scale == 0.0)
        scale = 1.0;
    for (col = 0; col < n; ++col) {
        /* max(range(col, n), key=lambda r: abs(m[r][col])): the first largest */
        piv = col;
        for (r = col + 1; r < n; ++r)
            if (fabs(m[r][col]) > fabs(m[piv][col]))
                piv = r;
        if (fabs(m[piv][col]) <= 1e-14 * scale) {
            set_error(err, SINGULAR);
            return;
        }
        if (piv != col)
            for (c = 0; c <= n; ++c) {
                const double t = m[col][c];
                m[col][c] = m[piv][c];
                m[piv][c] = t;
            }
        pivot = m[col][col];
        for (r = col + 1; r < n; ++r) {
            f = fdiv(m[r][col], pivot, err);
            if (f != 0.0)  /* `if f:` (NaN is true) */
                for (c = col; c <= n; ++c)
                    m[r][c] -= f * m[col][c];
        }
    }
    for (r = n - 1; r >= 0; --r) {
        double sum = 0.0;
        for (c = r + 1; c < n; ++c)
            sum += m[r][c] * x[c];
        s = m[r][n] - sum;
        x[r] = fdiv(s, m[r][r], err);
    }
}

/* Eigenvalues of a real symmetric matrix by the cyclic Jacobi method,
 * ascending (tol = 1e-14, max_sweeps = 100). */
static void symmetric_eigenvalues(int n, const double a[N_MAX][N_MAX], double *out, int *err)
{
    const double tol = 1e-14;
    const int max_sweeps = 100;
    double m[N_MAX][N_MAX], frob = 0.0, off;
    int i, j, p, q, kk, sweep;
    for (i = 0; i < n; ++i)
        for (j = 0; j < n; ++j)
            m[i][j] = a[i][j];
    /* Python 3.11's sum() of floats adds left to right from 0 (== 0.0 here) */
    for (i = 0; i < n; ++i)
        for (j = 0; j < n; ++j)
            frob += m[i][j] * m[i][j];
    frob = math_sqrt(frob, err);
    if (frob == 0.0)
        frob = 1.0;
    for (sweep = 0; sweep < max_sweeps; ++sweep) {
        off = 0.0;
        for (i = 0; i < n; ++i)
            for (j = 0; j < n; ++j)
                if (i != j)
                    off += float_pow2(m[i][j], err);
        off = math_sqrt(off, err);
        if (off <= tol * frob)
            break;
        for (p = 0; p < n - 1; ++p) {
            for (q = p + 1; q < n; ++q) {
                const double apq = m[p][q];
                double theta, t, c, s;
                if (fabs(apq) <= 1e-300)
                    continue;
                theta = fdiv(m[q][q] - m[p][p], 2.0 * apq, err);
                t = fdiv(copysign(1.0, theta), fabs(theta) + math_sqrt(theta * theta + 1.0, err), err);
                c = fdiv(1.0, math_sqrt(t * t + 1.0, err), err);
                s = t * c;
                for (kk = 0; kk < n; ++kk) {
                    const double akp = m[kk][p], akq = m[kk][q];
                    m[kk][p] = c * akp - s * akq;
                    m[kk][q] = s * akp + c * akq;
                }
                for (kk = 0; kk < n; ++kk) {
                    const double apk = m[p][kk], aqk = m[q][kk];
                    m[p][kk] = c * apk - s * aqk;
                    m[q][kk] = s * apk + c * aqk;
                }
            }
        }
    }
    /* sorted(m[i][i] for i in range(n)): stable, ascending on < */
    for (i = 0; i < n; ++i) {
        const double v = m[i][i];
        for (j = i; j > 0 && v < out[j - 1]; --j)
            out[j] = out[j - 1];
        out[j] = v;
    }
}

/* --- linearisation.py ---------------------------------------------------------------------- */

/* add(stiffness, vec): kmat[i][j] += stiffness * gi * gj over vec's items in their (dict) order */
static void add(double kmat[N_MAX][N_MAX], double stiffness, int count, const int *index, const double *g)
{
    int i, j;
    for (i = 0; i < count; ++i)
        for (j = 0; j < count; ++j)
            kmat[index[i]][index[j]] += stiffness * g[i] * g[j];
}

/* Linearised stiffness matrix [SI] with every contact engaged and every friction stuck. */
static void stiffness_matrix(const drive_constants *k, double kmat[N_MAX][N_MAX])
{
    const int n = n_coords(k);
    int i, j, c;
    for (i = 0; i < n; ++i)
        for (j = 0; j < n; ++j)
            kmat[i][j] = 0.0;
    if (k->table_friction) {
        const int index[1] = {TABLE};
        const double g[1] = {1.0};
        add(kmat, k->k_t, 1, index, g);
    }
    for (c = 0; c < k->n_chains; ++c) {
        {
            const int index[2] = {chain_pinion(k, c), TABLE};
            const double g[2] = {k->r1, -k->r2};
            add(kmat, k->k_m + fabs(k->k_n), 2, index, g);
        }
        if (!k->rigid) {
            {
                const int index[3] = {chain_phi(k, c), chain_z(k, c), chain_pinion(k, c)};
                const double g[3] = {k->a, 1.0, -k->r_wh};
                add(kmat, k->k_w, 3, index, g);
            }
            {
                const int index[1] = {chain_z(k, c)};
                const double g[1] = {1.0};
                add(kmat, k->k_ax, 1, index, g);
            }
            if (k->worm_friction) {
                const int index[3] = {chain_phi(k, c), chain_z(k, c), chain_pinion(k, c)};
                const double g[3] = {k->rc, -k->sl, k->sl * k->r_wh};
                add(kmat, k->k_s, 3, index, g);
            }
        }
    }
    if (k->k_p != 0.0) {
        const int index[2] = {chain_z(k, 0), chain_z(k, 1)};
        const double g[2] = {1.0, -1.0};
        add(kmat, k->k_p, 2, index, g);
    }
}

/* Undamped natural frequencies [rad/s] of stiffness_matrix, ascending; out[n_coords(k)]. */
static void natural_frequencies(const drive_constants *k, double *out, int *err)
{
    double kmat[N_MAX][N_MAX], a[N_MAX][N_MAX], s[N_MAX], lam[N_MAX];
    const int n = n_coords(k);
    int i, j;
    stiffness_matrix(k, kmat);
    for (i = 0; i < n; ++i)
        s[i] = fdiv(1.0, math_sqrt(k->masses[i], err), err);
    for (i = 0; i < n; ++i)
        for (j = 0; j < n; ++j)
            a[i][j] = kmat[i][j] * s[i] * s[j];
    symmetric_eigenvalues(n, (const double (*)[N_MAX])a, lam, err);
    for (i = 0; i < n; ++i)
        out[i] = math_sqrt(py_max(lam[i], 0.0), err);
}

/* --- integrator.py ------------------------------------------------------------------------- */

/* STEP_RULE_FACTOR, STEP_RULE_BASE and RK4_STABILITY_LIMIT: drive_constants.h */

/* Internal step [s] of the automatic rule: 1 ms / ceil(1 ms omega_max / STEP_RULE_FACTOR). */
static double automatic_step(double omega_max, int *err)
{
    const double h_raw = fdiv(STEP_RULE_FACTOR, omega_max, err);
    const double n = math_ceil(fdiv(STEP_RULE_BASE, h_raw, err), err);
    return fdiv(STEP_RULE_BASE, n, err);
}

/* Largest internal step [s] inside RK4's stability limit for the stiffest mode, 2 sqrt(2) / omega_max. */
static double stable_step_limit(double omega_max, int *err)
{
    return fdiv(RK4_STABILITY_LIMIT, omega_max, err);
}

/* --- assembly.py ------------------------------------------------------------------------------ */

static const double NO_INPUTS[3] = {0.0, 0.0, 0.0};
static const double NO_SLIP[3] = {0.0, 0.0, 0.0};

/* True when the preload deflects the drive measurably. */
static int needs_assembly(const drive_constants *k)
{
    return k->F0 > MIN_ASSEMBLY_FORCE;
}

/* ste(k, mesh_phase(k, theta_p, theta_2)) if k.ste_harmonics else (0.0, 0.0): eps */
static double ste_at(const drive_constants *k, double theta_p, double theta_2, int *err)
{
    double eps = 0.0, deps = 0.0;
    if (k->n_ste > 0 && ste(k, mesh_phase(k, theta_p, theta_2), &eps, &deps) != DRIVE_OK)
        set_error(err, TWIN_DOMAIN_ERROR);
    return eps;
}

/* The assembly state when the preload cannot close the gaps of the force path; x[n_states], slip[3].
 * Where the two gaps do not overlap (lo > hi) the wheel starts midway between the two contact limits. */
static void assemble_open(const drive_constants *k, double *x, double *slip, int *err)
{
    const double zc = fdiv(k->F0, k->k_ax + 2.0 * k->k_p, err);
    int i, c, it;
    for (i = 0; i < n_states(k); ++i)
        x[i] = 0.0;
    for (c = 0; c < 2; ++c) {
        const double sgn = c == 0 ? 1.0 : -1.0;
        const double z = sgn * zc;
        double theta = 0.0;
        for (it = 0; it < 3; ++it) {  /* the STE depends weakly on the angle through the mesh phase */
            const double eps = ste_at(k, theta, 0.0, err);
            double lo, hi, t1, t2;
            t1 = fdiv(eps - k->b, k->r1, err);
            t2 = fdiv(z - k->b_w, k->r_wh, err);
            lo = py_max(t1, t2);
            t1 = fdiv(eps + k->b, k->r1, err);
            t2 = fdiv(z + k->b_w, k->r_wh, err);
            hi = py_min(t1, t2);
            theta = 0.5 * (lo + hi);
        }
        x[position(chain_z(k, c))] = z;
        x[position(chain_pinion(k, c))] = theta;
    }
    slip[0] = 0.0;
    for (c = 0; c < 2; ++c)
        slip[c + 1] = k->rc * x[position(chain_phi(k, c))]
                      - k->sl * (x[position(chain_z(k, c))] - k->r_wh * x[position(chain_pinion(k, c))]);
}

/* The generalised coordinates q with the unknowns replaced by yv, as a state at rest: state_of(yv) */
static void state_of(const drive_constants *k, const double *q, const int *unknown_q, const double *yv, double *xx)
{
    double qq[N_MAX];
    int j;
    for (j = 0; j < n_coords(k); ++j)
        qq[j] = q[j];
    for (j = 0; j < 5; ++j)
        qq[unknown_q[j]] = yv[j];
    for (j = 0; j < n_states(k); ++j)
        xx[j] = 0.0;
    for (j = 0; j < n_coords(k); ++j)
        xx[position(j)] = qq[j];
}

/* residual(yv): the generalised forces m_j dv_j/dt with the friction forces yv[5], yv[6] */
static void residual(const drive_constants *k, const double *q, const int *unknown_q, const double *yv,
                     double *r, int *err)
{
    double xx[DRIVE_MAX_STATES], d[DRIVE_MAX_STATES];
    const double friction_override[3] = {yv[5], yv[6], 0.0};
    int j;
    state_of(k, q, unknown_q, yv, xx);
    set_error(err, derivatives(k, xx, NO_SLIP, NO_INPUTS, friction_override, d, NULL));
    for (j = 0; j < n_coords(k); ++j)
        r[j] = k->masses[j] * d[2 * j + 1];
}

/* State and slip positions of the preloaded assembly equilibrium (mode 1, compliant worms):
 * x[n_states], slip[3]. */
static void assemble(const drive_constants *k, double *x_out, double *slip_out, int *err)
{
    const int unknown_q[5] = {chain_z(k, 0), chain_pinion(k, 0), TABLE, chain_pinion(k, 1), chain_z(k, 1)};
    double d_g, d_w, q[N_MAX], y[7], dz, steps[7], xx[DRIVE_MAX_STATES], dxx[DRIVE_MAX_STATES];
    double r0[N_MAX], rj[N_MAX], yj[7], jac[N_MAX][N_MAX], minus_r0[N_MAX], dy[N_MAX];
    double friction_override[3];
    drive_forces out;
    int trial = 0;  /* the exception of the `try:` block */
    int i, j, c, it, preloaded = 0;

    d_g = fdiv(k->F0 * k->r_wh, k->r1 * k->k_m, err);
    d_w = fdiv(k->F0, k->k_w, err);

    /* contact-side initial guess */
    for (i = 0; i < n_coords(k); ++i)
        q[i] = 0.0;
    for (it = 0; it < 3; ++it) {
        for (c = 0; c < 2; ++c) {
            const double s = c == 0 ? 1.0 : -1.0;
            const int pinion = chain_pinion(k, c), z = chain_z(k, c);
            const double eps = ste_at(k, q[pinion], q[TABLE], err);
            q[pinion] = fdiv(k->r2 * q[TABLE] + eps + s * (k->b + d_g), k->r1, err);
            q[z] = s * (k->b_w + d_w) + k->r_wh * q[pinion];
        }
    }
    for (j = 0; j < 5; ++j)
        y[j] = q[unknown_q[j]];
    y[5] = fdiv(-k->F0 * k->a, k->rc, err);
    y[6] = fdiv(k->F0 * k->a, k->rc, err);

    /* finite-difference steps well inside the contact: the forces are piecewise linear and a
     * step larger than the expected deflection would cross into the backlash gap */
    dz = 1e-3 * py_min(d_w, d_g);
    steps[0] = dz;
    steps[1] = fdiv(dz, k->r1, err);
    steps[2] = fdiv(dz, k->r1, err);
    steps[3] = fdiv(dz, k->r1, err);
    steps[4] = dz;
    steps[5] = steps[6] = 1e-6 * k->F0;
    if (*err != 0)
        return;

    memset(&out, 0, sizeof out);
    for (it = 0; it < 20 && trial == 0; ++it) {
        int converged = 1;
        residual(k, q, unknown_q, y, r0, &trial);
        for (j = 0; j < 7 && trial == 0; ++j) {
            for (i = 0; i < 7; ++i)
                yj[i] = y[i];
            yj[j] += steps[j];
            residual(k, q, unknown_q, yj, rj, &trial);
            for (i = 0; i < 7; ++i)
                jac[i][j] = fdiv(rj[i] - r0[i], steps[j], &trial);
        }
        for (i = 0; i < 7; ++i)
            minus_r0[i] = -r0[i];
        if (trial != 0)
            break;
        solve(7, (const double (*)[N_MAX])jac, minus_r0, dy, &trial);
        if (trial != 0)
            break;
        for (i = 0; i < 7; ++i)
            y[i] = y[i] + dy[i];
        for (i = 0; i < 5 && converged; ++i)
            converged = fabs(dy[i]) <= 1e-13 + 1e-12 * fabs(y[i]);
        if (converged)
            break;
    }
    if (trial == 0) {
        state_of(k, q, unknown_q, y, xx);
        friction_override[0] = y[5];
        friction_override[1] = y[6];
        friction_override[2] = 0.0;
        set_error(&trial, derivatives(k, xx, NO_SLIP, NO_INPUTS, friction_override, dxx, &out));
        preloaded = out.mesh_contact[0] == 1 && out.mesh_contact[1] == -1;
    }
    if (value_error(trial)) {
        preloaded = 0;  /* except ValueError: */
    } else if (trial != 0) {
        set_error(err, trial);  /* any other exception propagates */
        return;
    }
    if (!preloaded) {
        assemble_open(k, x_out, slip_out, err);
        return;
    }
    state_of(k, q, unknown_q, y, x_out);
    slip_out[0] = x_out[position(TABLE)];
    slip_out[1] = 0.0;
    slip_out[2] = 0.0;
    for (c = 0; c < 2; ++c) {
        const double phi = x_out[position(chain_phi(k, c))], z = x_out[position(chain_z(k, c))];
        const double thp = x_out[position(chain_pinion(k, c))];
        const double xs = k->rc * phi - k->sl * (z - k->r_wh * thp);
        double ff = y[5 + c];
        if (k->worm_friction) {
            const double lim = k->mu_s * fabs(out.worm_force[c]) * k->inv_normal;
            ff = py_max(-lim, py_min(lim, ff));
            slip_out[c + 1] = xs - fdiv(ff, k->k_s, err);
        } else {
            slip_out[c + 1] = xs;
        }
    }
}

/* --- model.py: DriveModel.__init__ ------------------------------------------------------------ */

/* The exception `err` as its drive_setup_status, and str(exc) in (message, n). */
static int report(int err, char *message, size_t n)
{
    static const struct {
        int code, status;
        const char *text;
    } exceptions[] = {
        {ZERO_DIVISION, DRIVE_SETUP_ZERO_DIVISION_ERROR, "float division by zero"},
        {CEIL_INFINITY, DRIVE_SETUP_OVERFLOW_ERROR, "cannot convert float infinity to integer"},
        {CEIL_NAN, DRIVE_SETUP_VALUE_ERROR, "cannot convert float NaN to integer"},
        {SINGULAR, DRIVE_SETUP_VALUE_ERROR, "singular linear system"},
        {TWIN_DOMAIN_ERROR, DRIVE_SETUP_VALUE_ERROR, "math domain error"},
    };
    size_t i;
    if (err == 0)
        return say(DRIVE_SETUP_OK, message, n, NULL);
    if (err == TWIN_OVERFLOW)  /* OverflowError(errno, strerror(errno)) of float ** */
        return say(DRIVE_SETUP_OVERFLOW_ERROR, message, n, "(%d, '%s')", ERANGE, strerror(ERANGE));
    for (i = 0; exceptions[i].code != err && i + 1 < sizeof exceptions / sizeof exceptions[0]; ++i)
        ;
    return say(exceptions[i].status, message, n, "%s", exceptions[i].text);  /* the last entry if none matches */
}

int drive_setup(const drive_parameters_values *p, drive_constants *k, double *x, double *slip, double *h,
                double *omega_max, double *energy_reference, char *message, size_t n)
{
    int err = 0;
    double omega[N_MAX], h_user, limit, e;
    char a[TWIN_NUMBER_CHARS], b[TWIN_NUMBER_CHARS], c[TWIN_NUMBER_CHARS], d[TWIN_NUMBER_CHARS], v[VALUE_CHARS];
    int status, i;

    if ((status = drive_setup_validate(p, message, n)) != DRIVE_SETUP_OK)
        return status;
    /* self.preset_values = PRESETS[p["preset"]](p) is computed again, identically, by drive_constants */
    drive_constants_of(p, k, &err);
    if (err != 0)
        return report(err, message, n);
    for (i = 0; i < DRIVE_MAX_STATES; ++i)
        x[i] = 0.0;
    for (i = 0; i < DRIVE_MAX_SLIPS; ++i)
        slip[i] = 0.0;  /* table, worm A, worm B slip positions */
    natural_frequencies(k, omega, &err);
    if (err != 0)
        return report(err, message, n);
    *omega_max = omega[n_coords(k) - 1];
    if (!(isfinite(*omega_max) && *omega_max > 0.0))  /* integrator.check_modes */
        return say(DRIVE_SETUP_VALUE_ERROR, message, n, "the highest natural frequency omega_max = %s rad/s of these "
                   "parameters is not finite and positive; check the stiffnesses and inertias",
                   number_text(a, *omega_max));
    h_user = num(&p->solver_internalStep);
    limit = stable_step_limit(*omega_max, &err);
    if (err != 0)
        return report(err, message, n);
    if (h_user > limit)
        return say(DRIVE_SETUP_VALUE_ERROR, message, n, "parameter solver.internalStep = %s s exceeds RK4's stability "
                   "limit 2 sqrt(2) / omega_max = %s s of this drive's stiffest mode (omega_max = %s rad/s); allowed: "
                   "(0, %s] s, or 0 for the automatic rule", value_text(v, &p->solver_internalStep),
                   number_text(a, limit), number_text(b, *omega_max), number_text(c, limit));
    *h = h_user > 0.0 ? h_user : automatic_step(*omega_max, &err);
    if (err != 0)
        return report(err, message, n);
    if (!(1.0 / *h <= MAX_STEP_RATE))  /* integrator.check_step_rate */
        return say(DRIVE_SETUP_VALUE_ERROR, message, n, "the internal step %s s needs %s internal steps per simulated "
                   "second, more than MAX_STEP_RATE = %s (omega_max = %s rad/s); lower the stiffest mode (stiffnesses, "
                   "inertias) or raise solver.internalStep", number_text(a, *h), number_text(b, 1.0 / *h),
                   number_text(c, MAX_STEP_RATE), number_text(d, *omega_max));
    if (needs_assembly(k)) {
        assemble(k, x, slip, &err);
        if (err != 0)
            return report(err, message, n);
    }
    /* energy() of the start state: the reference of the system.energy output */
    set_error(&err, energy(k, x, slip, &e));  /* DRIVE_DOMAIN_ERROR or DRIVE_OVERFLOW: twin_math.h's codes */
    if (err != 0)
        return report(err, message, n);
    *energy_reference = e;
    if (!isfinite(e))  /* integrator.check_start_energy */
        return say(DRIVE_SETUP_VALUE_ERROR, message, n, "the energy of the start state %s J is not finite; check the "
                   "stiffnesses, inertias and the preload", number_text(a, e));
    return report(err, message, n);  /* "" */
}

/* --- signals.py: calculated_values ---------------------------------------------------------------- */

int drive_setup_calculated(const drive_constants *k, double h, double omega_max, double *values, char *message,
                           size_t n)
{
    int err = 0;
    double eta_f, eta_b;
    int locking;
    worm_efficiencies(k->lam, k->mu, k->alpha_n, &eta_f, &eta_b, &err);
    locking = self_locking(k->lam, k->mu_s, k->alpha_n, &err);
    if (err != 0)
        return report(err, message, n);
    values[DRIVE_CALC_GEAR_PINION_RADIUS] = k->r1;
    values[DRIVE_CALC_GEAR_WHEEL_RADIUS] = k->r2;
    values[DRIVE_CALC_MESH_MEAN_STIFFNESS] = k->k_m;
    values[DRIVE_CALC_MESH_STIFFNESS_AMPLITUDE] = k->k_n;
    values[DRIVE_CALC_MESH_EQUIVALENT_MASS] = k->m_e;
    values[DRIVE_CALC_MESH_DAMPING] = k->c_mesh;
    values[DRIVE_CALC_WORM_PITCH_RADIUS] = k->r_w;
    values[DRIVE_CALC_WORM_FORWARD_EFFICIENCY] = eta_f;
    values[DRIVE_CALC_WORM_BACK_DRIVE_EFFICIENCY] = eta_b;
    values[DRIVE_CALC_WORM_SELF_LOCKING] = locking ? 1.0 : 0.0;
    values[DRIVE_CALC_DRIVE_TOTAL_RATIO] = k->i_w * k->rho;  /* DriveModel.total_ratio */
    values[DRIVE_CALC_SOLVER_STEP] = h;
    values[DRIVE_CALC_SOLVER_OMEGA_MAX] = omega_max;
    return report(err, message, n);
}

/* --- build checks ------------------------------------------------------------------------------------ */

const char *drive_setup_values_signature(void)
{
    return DRIVE_SETUP_VALUES_SIGNATURE;
}

size_t drive_setup_values_size(void)
{
    return sizeof(drive_parameters_values);
}
