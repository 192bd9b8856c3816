/* Model-independent FMI 2.0 co-simulation plumbing ("fs_": FMI slave).
 *
 * fmi2_slave.c implements every fmi2* function a co-simulation FMU exports;
 * a model supplies one `fs_model` (named `fs_model_definition`) that
 * describes its variables and two hooks, and writes no FMI code itself.
 *
 * The model's data is ONE flat struct of `data_size` bytes (no pointers):
 * every variable's value and every internal state.  That is what makes the
 * FMU state a plain copy and the serialized state a plain byte image, and
 * what lets a failed step be rolled back by copying the data back.
 *
 * A model, in short (see position_controller.c; the table is generated, never hand-written):
 *
 *     typedef struct { my_values values; double x[4]; } my_data;    values first: table offsets
 *     static const fs_variable vars[] = {{.vr = 0, .name = "k", .type = FS_REAL,
 *         .causality = FS_PARAMETER, .variability = FS_FIXED, .unit = "1",
 *         .offset = offsetof(my_values, k), .start = 1.0, .range = FS_HAS_MIN, .min = 0.0}, ...};
 *     static fmi2Status init(fs_instance *fi) { my_data *m = fi->data; ...; return fmi2OK; }
 *     static fmi2Status step(fs_instance *fi, fmi2Real t, fmi2Real h) { ... }
 *     const fs_model fs_model_definition = {"MyModel", MY_GUID, vars, N, sizeof(my_data), init, step};
 *
 * Contract of the plumbing (what a host sees):
 *  - a refused call (unknown value reference, wrong type, wrong state,
 *    out-of-range or non-finite value, bad step, NULL pointer, foreign or
 *    corrupt state) returns fmi2Error, logs the cause and changes nothing:
 *    the instance stays in its state and can go on or be freed (only a failing model `set` hook can
 *    leave the elements of an fmi2Set* array before it stored);
 *  - fmi2Fatal is never returned;
 *  - a step is transactional: if the model's step hook returns worse than
 *    fmi2Warning, the data are restored and the time does not advance.
 *
 * Serialized FMU state (native byte order and struct layout; the header
 * rejects a blob from another model, another build or a damaged copy):
 *     offset size
 *       0     8   magic "FS2STATE"
 *       8     4   format version (1)
 *      12     4   header size (156)
 *      16    64   model identifier, NUL padded
 *      80    64   GUID, NUL padded
 *     144     8   payload size
 *     152     4   CRC-32 (zlib's) of the whole blob with these 4 bytes set to 0
 *     156         payload: phase (4), time, start time, stop time (8 each),
 *                 stop time defined (4), then the model's data (data_size)
 */
#ifndef FMI2_SLAVE_H
#define FMI2_SLAVE_H

#include <stddef.h>
#include "fmi2Functions.h"

typedef enum { FS_REAL, FS_INTEGER, FS_BOOLEAN, FS_STRING } fs_type;
typedef enum { FS_PARAMETER, FS_CALCULATED_PARAMETER, FS_INPUT, FS_OUTPUT, FS_LOCAL, FS_INDEPENDENT } fs_causality;
typedef enum { FS_CONSTANT, FS_FIXED, FS_TUNABLE, FS_DISCRETE, FS_CONTINUOUS } fs_variability;

/* Flags of fs_variable.range: which of min/max apply, and whether min itself is excluded (x > min). */
#define FS_HAS_MIN 1u
#define FS_HAS_MAX 2u
#define FS_MIN_EXCLUSIVE 4u

/* Strings live inside the model's data (so that states stay flat): char name[FS_STRING_MAX]. */
#define FS_STRING_MAX 256
#define FS_MESSAGE_MAX 1024

/* Log categories: X(enum, name, description).  native_build.py reads this list for <LogCategories>. */
#define FS_LOG_CATEGORIES(X) \
    X(FS_LOG_WARNING, "logStatusWarning", "Messages with status fmi2Warning (always on)") \
    X(FS_LOG_DISCARD, "logStatusDiscard", "Messages with status fmi2Discard (always on)") \
    X(FS_LOG_ERROR, "logStatusError", "Messages with status fmi2Error (always on)") \
    X(FS_LOG_EVENTS, "logEvents", "Informative messages of the model (debug logging)") \
    X(FS_LOG_ALL, "logAll", "All messages")
#define FS_ENUM_(id, name, text) id,
typedef enum { FS_LOG_CATEGORIES(FS_ENUM_) FS_N_LOG_CATEGORIES } fs_log_category;
#undef FS_ENUM_

typedef enum {
    FS_INSTANTIATED = 1, FS_INITIALIZATION = 2, FS_STEP_COMPLETE = 4, FS_STEP_FAILED = 8,
    FS_TERMINATED = 16, FS_ERROR = 32
} fs_phase;

typedef struct fs_instance fs_instance;
typedef struct fs_variable fs_variable;

/* Optional per-variable hooks.  The field at `offset` is always the variable's storage (the checks and
 * the FMU state rely on it); the hooks add behaviour around it:
 *   get   runs before the field is read, to compute it on demand;
 *   set   runs after the field was written, to react (e.g. re-derive constants of a tunable parameter);
 *   check runs after the range check of a parameter or input, on set, at exitInitializationMode and on
 *         deserialization, with `value` pointing to the candidate fmi2Real/Integer/Boolean/String; it
 *         must log why it refuses.
 * Returning worse than fmi2Warning fails the FMI call with fmi2Error. */
typedef fmi2Status (*fs_get_fn)(fs_instance *fi, const fs_variable *v, void *value);
typedef fmi2Status (*fs_set_fn)(fs_instance *fi, const fs_variable *v, const void *value);
typedef fmi2Status (*fs_check_fn)(fs_instance *fi, const fs_variable *v, const void *value);

struct fs_variable {
    fmi2ValueReference vr;      /* the table is sorted by vr, strictly increasing */
    const char *name;
    fs_type type;
    fs_causality causality;
    fs_variability variability;
    const char *unit;           /* for messages */
    size_t offset;              /* of the value in the model's data: fmi2Real/Integer/Boolean or char[FS_STRING_MAX] */
    double start;               /* Real, Integer, Boolean start (0 for outputs: their value before the first step) */
    const char *start_string;   /* String start (NULL: "") */
    unsigned range;             /* FS_HAS_MIN | FS_HAS_MAX | FS_MIN_EXCLUSIVE */
    double min, max;
    fs_get_fn get;
    fs_set_fn set;
    fs_check_fn check;
};

typedef struct {
    const char *identifier;     /* modelIdentifier */
    const char *guid;
    const fs_variable *variables;
    size_t n_variables;
    size_t data_size;           /* sizeof the model's data struct */
    /* exitInitializationMode, after every parameter and input passed its checks: derive constants and
     * the initial state from the parameters.  Worse than fmi2Warning: initialization refused, data restored. */
    fmi2Status (*initialize)(fs_instance *fi);
    /* Advance from t (the host's communication point) by h > 0.  Worse than fmi2Warning: data restored;
     * fmi2Error means refused (the instance stays step-complete), fmi2Discard moves it to step-failed. */
    fmi2Status (*step)(fs_instance *fi, fmi2Real t, fmi2Real h);
    /* Optional (NULL: none): is `data`, the model's data of a deserialized FMU state in `phase` whose
     * parameters and inputs passed their checks, consistent?  Every field beyond the variables (derived
     * constants, internal state) must be checked: the CRC only proves the blob unchanged since it was
     * sealed, not that it was sealed by this FMU.  It must log why it refuses; worse than fmi2Warning:
     * fmi2DeSerializeFMUstate fails with fmi2Error. */
    fmi2Status (*check_state)(fs_instance *fi, const void *data, fs_phase phase);
} fs_model;

/* The one model of this shared library, defined by the model's C file. */
extern const fs_model fs_model_definition;

struct fs_instance {
    unsigned magic;
    const fs_model *model;
    char *name;
    fmi2CallbackFunctions callbacks;    /* a copy: the host's struct need not outlive fmi2Instantiate */
    void *(*alloc)(size_t, size_t);
    void (*release)(void *);
    unsigned log_mask;
    fs_phase phase;
    /* The clock: part of the FMU state. */
    fmi2Real time, start_time, stop_time;
    fmi2Boolean stop_time_defined;
    void *data;                         /* the model's data (model->data_size bytes); models read and write it */
    void *backup;                       /* data before the current step or initialization, for the rollback */
    struct fs_state *states;            /* FMU states handed out and not yet freed */
    char message[FS_MESSAGE_MAX];
};

/* Log through the host's callback; the category follows from the status (fmi2OK: logEvents). */
void fs_log(fs_instance *fi, fmi2Status status, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

#endif
