/* Model-independent FMI 2.0 co-simulation plumbing: see fmi2_slave.h for the contract. */
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2_slave.h"
#include "twin_math.h" /* number_text: parameters.value_text of a number */

#define FS_MAGIC 0x46533249u /* marks a live instance: a freed or foreign pointer is refused, best effort */
#define FS_STATE_MAGIC "FS2STATE"
#define FS_STATE_VERSION 1u
#define FS_NAME_FIELD 64
#define FS_STATE_HEADER 156u
#define FS_CRC_OFFSET 152u
#define FS_STATE_CLOCK (4u + 3u * 8u + 4u)

#define ANY_PHASE (FS_INSTANTIATED | FS_INITIALIZATION | FS_STEP_COMPLETE | FS_STEP_FAILED | FS_TERMINATED | FS_ERROR)
#define GET_PHASES (FS_INITIALIZATION | FS_STEP_COMPLETE | FS_STEP_FAILED | FS_TERMINATED | FS_ERROR)
#define SET_PHASES (FS_INSTANTIATED | FS_INITIALIZATION | FS_STEP_COMPLETE)
#define STATUS_PHASES (FS_STEP_COMPLETE | FS_STEP_FAILED | FS_TERMINATED | FS_ERROR)
#define FAILED(status) ((status) > fmi2Warning)

typedef struct fs_state {
    struct fs_state *next;
    fs_phase phase;
    fmi2Real time, start_time, stop_time;
    fmi2Boolean stop_time_defined;
    unsigned char data[];
} fs_state;

#define FS_NAME_(id, name, text) name,
static const char *const category_names[] = {FS_LOG_CATEGORIES(FS_NAME_)};
#undef FS_NAME_
/* Status messages cannot be switched off: a refused call must always say why. */
#define ALWAYS_LOGGED ((1u << FS_LOG_WARNING) | (1u << FS_LOG_DISCARD) | (1u << FS_LOG_ERROR))
#define ALL_LOGGED ((1u << FS_N_LOG_CATEGORIES) - 1u)

#define UNIT(v) ((v)->unit ? (v)->unit : "1")

static const char *const type_names[] = {"Real", "Integer", "Boolean", "String"};
static const char *const causality_names[] = {"parameter", "calculated parameter", "input", "output", "local",
                                              "independent variable"};

static const char *phase_name(unsigned phase) {
    switch (phase) {
    case FS_INSTANTIATED: return "instantiated";
    case FS_INITIALIZATION: return "initializationMode";
    case FS_STEP_COMPLETE: return "stepComplete";
    case FS_STEP_FAILED: return "stepFailed";
    case FS_TERMINATED: return "terminated";
    case FS_ERROR: return "error";
    default: return "?";
    }
}

/* ---- logging -------------------------------------------------------------------------------------- */

static void emit(const fmi2CallbackFunctions *cb, const char *instance, fmi2Status status, fs_log_category cat,
                 const char *text) {
    /* The logger treats the message as a printf format: double every '%' of the text. */
    char escaped[FS_MESSAGE_MAX];
    size_t j = 0;
    if (!cb || !cb->logger) return;
    for (; *text && j + 2 < sizeof escaped; text++) {
        if (*text == '%') escaped[j++] = '%';
        escaped[j++] = *text;
    }
    escaped[j] = '\0';
    cb->logger(cb->componentEnvironment, instance, status, category_names[cat], escaped);
}

static fs_log_category category_of(fmi2Status status) {
    switch (status) {
    case fmi2OK: return FS_LOG_EVENTS;
    case fmi2Warning: return FS_LOG_WARNING;
    case fmi2Discard: return FS_LOG_DISCARD;
    default: return FS_LOG_ERROR;
    }
}

static void vlog(fs_instance *fi, fmi2Status status, const char *format, va_list args) {
    fs_log_category cat = category_of(status);
    if (!(fi->log_mask & (1u << cat))) return;
    vsnprintf(fi->message, sizeof fi->message, format, args);
    emit(&fi->callbacks, fi->name, status, cat, fi->message);
}

void fs_log(fs_instance *fi, fmi2Status status, const char *format, ...) {
    va_list args;
    if (!fi) return;
    va_start(args, format);
    vlog(fi, status, format, args);
    va_end(args);
}

/* Log an error and return fmi2Error: every refusal goes through here. */
static fmi2Status refuse(fs_instance *fi, const char *format, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 2, 3)))
#endif
    ;
static fmi2Status refuse(fs_instance *fi, const char *format, ...) {
    va_list args;
    va_start(args, format);
    vlog(fi, fmi2Error, format, args);
    va_end(args);
    return fmi2Error;
}

/* ---- instance checks ------------------------------------------------------------------------------ */

/* The instance behind c if `function` may be called in its phase; NULL (after logging) otherwise. */
static fs_instance *begin(fmi2Component c, const char *function, unsigned phases) {
    fs_instance *fi = (fs_instance *)c;
    char allowed[128] = "";
    unsigned bit;
    if (!fi || fi->magic != FS_MAGIC) return NULL; /* no instance, so no logger to tell */
    if (fi->phase & phases) return fi;
    for (bit = 1; bit <= FS_ERROR; bit <<= 1) {
        if (!(phases & bit)) continue;
        if (allowed[0]) strcat(allowed, ", ");
        strcat(allowed, phase_name(bit));
    }
    refuse(fi, "%s is not allowed in state %s (allowed in: %s)", function, phase_name(fi->phase), allowed);
    return NULL;
}

#define BEGIN(function, phases)                              \
    fs_instance *fi = begin(c, function, phases);            \
    if (!fi) return fmi2Error

/* ---- variables ------------------------------------------------------------------------------------ */

static const fs_variable *find(const fs_model *m, fmi2ValueReference vr) {
    size_t lo = 0, hi = m->n_variables;
    while (lo < hi) {
        size_t mid = lo + (hi - lo) / 2;
        if (m->variables[mid].vr == vr) return &m->variables[mid];
        if (m->variables[mid].vr < vr) lo = mid + 1;
        else hi = mid;
    }
    return NULL;
}

static size_t type_size(fs_type type) {
    switch (type) {
    case FS_REAL: return sizeof(fmi2Real);
    case FS_INTEGER: return sizeof(fmi2Integer);
    case FS_BOOLEAN: return sizeof(fmi2Boolean);
    default: return sizeof(fmi2String);
    }
}

static size_t field_size(fs_type type) { return type == FS_STRING ? FS_STRING_MAX : type_size(type); }

static void load(const void *data, const fs_variable *v, void *value) {
    const char *p = (const char *)data + v->offset;
    if (v->type == FS_STRING) *(fmi2String *)value = p;
    else memcpy(value, p, type_size(v->type));
}

static void store(void *data, const fs_variable *v, const void *value) {
    char *p = (char *)data + v->offset;
    if (v->type == FS_BOOLEAN) {
        fmi2Boolean b = *(const fmi2Boolean *)value != fmi2False;
        memcpy(p, &b, sizeof b);
    } else if (v->type == FS_STRING) {
        fmi2String s = *(const fmi2String *)value;
        memcpy(p, s, strlen(s) + 1); /* length checked by check_value */
    } else {
        memcpy(p, value, type_size(v->type));
    }
}

static void apply_start_values(fs_instance *fi) {
    const fs_model *m = fi->model;
    size_t i;
    memset(fi->data, 0, m->data_size);
    for (i = 0; i < m->n_variables; i++) {
        const fs_variable *v = &m->variables[i];
        char *p = (char *)fi->data + v->offset;
        fmi2Real r = v->start;
        fmi2Integer n = (fmi2Integer)v->start;
        fmi2Boolean b = v->start != 0.0;
        switch (v->type) {
        case FS_REAL: memcpy(p, &r, sizeof r); break;
        case FS_INTEGER: memcpy(p, &n, sizeof n); break;
        case FS_BOOLEAN: memcpy(p, &b, sizeof b); break;
        case FS_STRING: strncpy(p, v->start_string ? v->start_string : "", FS_STRING_MAX - 1); break;
        }
    }
}

static void range_text(const fs_variable *v, char *out, size_t n) {
    char lo[TWIN_NUMBER_CHARS], hi[TWIN_NUMBER_CHARS];
    if (v->type == FS_INTEGER) {
        if (v->range & FS_HAS_MIN) snprintf(lo, sizeof lo, "%.0f", v->min); else strcpy(lo, "-inf");
        if (v->range & FS_HAS_MAX) snprintf(hi, sizeof hi, "%.0f", v->max); else strcpy(hi, "inf");
        snprintf(out, n, "integers %s ... %s", lo, hi);
        return;
    }
    number_text(lo, v->min);
    number_text(hi, v->max);
    switch (v->range & (FS_HAS_MIN | FS_HAS_MAX)) {
    case FS_HAS_MIN: snprintf(out, n, "%s %s", v->range & FS_MIN_EXCLUSIVE ? ">" : ">=", lo); break;
    case FS_HAS_MAX: snprintf(out, n, "<= %s", hi); break;
    case FS_HAS_MIN | FS_HAS_MAX:
        snprintf(out, n, "%s %s and <= %s", v->range & FS_MIN_EXCLUSIVE ? ">" : ">=", lo, hi); break;
    default: snprintf(out, n, "finite");
    }
}

/* Is `value` acceptable for parameter or input v?  Logs the cause (prefixed by `where`) if not. */
static fmi2Status check_value(fs_instance *fi, const char *where, const fs_variable *v, const void *value) {
    const char *what = causality_names[v->causality];
    char text[TWIN_NUMBER_CHARS], allowed[96];
    double x;
    int bad = 0;
    if (v->type == FS_STRING) {
        fmi2String s = *(const fmi2String *)value;
        if (!s) return refuse(fi, "%s: %s %s: NULL string", where, what, v->name);
        if (strlen(s) >= FS_STRING_MAX)
            return refuse(fi, "%s: %s %s: string of %lu characters, at most %d allowed", where, what, v->name,
                          (unsigned long)strlen(s), FS_STRING_MAX - 1);
        return v->check ? (FAILED(v->check(fi, v, value)) ? fmi2Error : fmi2OK) : fmi2OK;
    }
    if (v->type == FS_BOOLEAN) return v->check ? (FAILED(v->check(fi, v, value)) ? fmi2Error : fmi2OK) : fmi2OK;
    x = v->type == FS_REAL ? *(const fmi2Real *)value : (double)*(const fmi2Integer *)value;
    if (v->type == FS_REAL && !isfinite(x)) {
        if (v->causality == FS_INPUT)
            return refuse(fi, "%s: input %s = %s [%s] is not finite", where, v->name, number_text(text, x),
                          UNIT(v));
        bad = 1;
    }
    if (v->range & FS_HAS_MIN) bad |= (v->range & FS_MIN_EXCLUSIVE) ? !(x > v->min) : !(x >= v->min);
    if (v->range & FS_HAS_MAX) bad |= !(x <= v->max);
    if (bad) {
        range_text(v, allowed, sizeof allowed);
        if (v->type == FS_INTEGER) snprintf(text, sizeof text, "%d", *(const fmi2Integer *)value);
        else number_text(text, x);
        return refuse(fi, "%s: %s %s = %s [%s] out of range; allowed: %s", where, what, v->name, text, UNIT(v),
                      allowed);
    }
    return v->check ? (FAILED(v->check(fi, v, value)) ? fmi2Error : fmi2OK) : fmi2OK;
}

/* Check every parameter and input held in `data` (the instance's or a candidate state's). */
static fmi2Status check_all(fs_instance *fi, const char *where, const void *data) {
    const fs_model *m = fi->model;
    size_t i;
    for (i = 0; i < m->n_variables; i++) {
        const fs_variable *v = &m->variables[i];
        union { fmi2Real r; fmi2Integer n; fmi2Boolean b; fmi2String s; } value;
        char text[FS_STRING_MAX];
        if (v->causality != FS_PARAMETER && v->causality != FS_INPUT) continue;
        if (v->type == FS_STRING) {
            /* a state's bytes need not hold a terminated string: copy at most the field */
            memcpy(text, (const char *)data + v->offset, FS_STRING_MAX);
            if (!memchr(text, '\0', FS_STRING_MAX)) return refuse(fi, "%s: string %s is not terminated", where, v->name);
            value.s = text;
        } else {
            load(data, v, &value);
        }
        if (FAILED(check_value(fi, where, v, &value))) return fmi2Error;
    }
    return fmi2OK;
}

/* May v be set now?  FMI 2.0 co-simulation: fixed parameters until initialization ends, tunable
 * parameters and inputs also afterwards; outputs and calculated values never. */
static fmi2Status check_settable(fs_instance *fi, const char *function, const fs_variable *v) {
    const char *what = causality_names[v->causality];
    if (v->causality != FS_PARAMETER && v->causality != FS_INPUT)
        return refuse(fi, "%s: %s %s (value reference %u) cannot be set: the FMU computes it", function, what,
                      v->name, v->vr);
    if (v->variability == FS_CONSTANT)
        return refuse(fi, "%s: %s %s is a constant", function, what, v->name);
    if (fi->phase == FS_STEP_COMPLETE && v->causality == FS_PARAMETER && v->variability != FS_TUNABLE)
        return refuse(fi, "%s: parameter %s is fixed: it cannot be set after initialization", function, v->name);
    return fmi2OK;
}

/* The variable `vr` if it has `type`; NULL (after logging) otherwise. */
static const fs_variable *typed(fs_instance *fi, const char *function, fs_type type, fmi2ValueReference vr) {
    const fs_variable *v = find(fi->model, vr);
    if (!v) return refuse(fi, "%s: unknown value reference %u", function, vr), NULL;
    if (v->type != type)
        return refuse(fi, "%s: variable %s (value reference %u) has type %s, not %s", function, v->name, vr,
                      type_names[v->type], type_names[type]), NULL;
    return v;
}

static fmi2Status get_values(fmi2Component c, const char *function, fs_type type, const fmi2ValueReference vr[],
                             size_t nvr, void *value) {
    size_t i, size = type_size(type);
    BEGIN(function, GET_PHASES);
    if (nvr && (!vr || !value)) return refuse(fi, "%s: NULL value-reference or value array", function);
    for (i = 0; i < nvr; i++)
        if (!typed(fi, function, type, vr[i])) return fmi2Error;
    for (i = 0; i < nvr; i++) {
        const fs_variable *v = find(fi->model, vr[i]);
        if (v->get && FAILED(v->get(fi, v, (char *)value + i * size))) return fmi2Error;
        load(fi->data, v, (char *)value + i * size);
    }
    return fmi2OK;
}

static fmi2Status set_values(fmi2Component c, const char *function, fs_type type, const fmi2ValueReference vr[],
                             size_t nvr, const void *value) {
    size_t i, size = type_size(type);
    BEGIN(function, SET_PHASES);
    if (nvr && (!vr || !value)) return refuse(fi, "%s: NULL value-reference or value array", function);
    /* All or nothing: check every element before storing any. */
    for (i = 0; i < nvr; i++) {
        const fs_variable *v = typed(fi, function, type, vr[i]);
        if (!v || FAILED(check_settable(fi, function, v))) return fmi2Error;
        if (FAILED(check_value(fi, function, v, (const char *)value + i * size))) return fmi2Error;
    }
    for (i = 0; i < nvr; i++) {
        const fs_variable *v = find(fi->model, vr[i]);
        store(fi->data, v, (const char *)value + i * size);
        if (v->set && FAILED(v->set(fi, v, (const char *)value + i * size))) return fmi2Error;
    }
    return fmi2OK;
}

/* ---- FMU states ----------------------------------------------------------------------------------- */

/* Only states this instance handed out are touched: a foreign pointer is refused, never dereferenced. */
static fs_state **find_state(fs_instance *fi, fmi2FMUstate state) {
    fs_state **p;
    for (p = &fi->states; *p; p = &(*p)->next)
        if (*p == (fs_state *)state) return p;
    return NULL;
}

static fs_state *new_state(fs_instance *fi) {
    fs_state *s = (fs_state *)fi->alloc(1, sizeof(fs_state) + fi->model->data_size);
    if (!s) return NULL;
    memset(s, 0, sizeof(fs_state) + fi->model->data_size);
    s->next = fi->states;
    fi->states = s;
    return s;
}

static size_t serialized_size(const fs_instance *fi) { return FS_STATE_HEADER + FS_STATE_CLOCK + fi->model->data_size; }

static uint32_t crc32_update(uint32_t crc, const unsigned char *p, size_t n) {
    int k;
    crc = ~crc;
    while (n--) {
        crc ^= *p++;
        for (k = 0; k < 8; k++) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
    }
    return ~crc;
}

static uint32_t blob_crc(const unsigned char *blob, size_t size) {
    static const unsigned char zeros[4] = {0, 0, 0, 0};
    uint32_t crc = crc32_update(0, blob, FS_CRC_OFFSET);
    crc = crc32_update(crc, zeros, 4);
    return crc32_update(crc, blob + FS_CRC_OFFSET + 4, size - FS_CRC_OFFSET - 4);
}

static unsigned char *put_bytes(unsigned char *p, const void *value, size_t n) {
    memcpy(p, value, n);
    return p + n;
}

static const unsigned char *get(const unsigned char *p, void *value, size_t n) {
    memcpy(value, p, n);
    return p + n;
}

static void name_field(char field[FS_NAME_FIELD], const char *text) {
    memset(field, 0, FS_NAME_FIELD);
    strncpy(field, text, FS_NAME_FIELD - 1);
}

/* ---- FMI functions: common -------------------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    unsigned mask = ALWAYS_LOGGED;
    size_t i;
    BEGIN("fmi2SetDebugLogging", ANY_PHASE);
    if (loggingOn && nCategories == 0) mask = ALL_LOGGED;
    if (loggingOn && nCategories && !categories) return refuse(fi, "fmi2SetDebugLogging: NULL category array");
    for (i = 0; loggingOn && i < nCategories; i++) {
        int k, found = -1;
        if (!categories[i]) return refuse(fi, "fmi2SetDebugLogging: NULL category name");
        for (k = 0; k < FS_N_LOG_CATEGORIES; k++)
            if (strcmp(categories[i], category_names[k]) == 0) found = k;
        if (found < 0) return refuse(fi, "fmi2SetDebugLogging: unknown log category %s", categories[i]);
        mask |= found == FS_LOG_ALL ? ALL_LOGGED : 1u << found;
    }
    fi->log_mask = mask;
    return fmi2OK;
}

static fmi2Status check_table(const fs_model *m, char *why, size_t n) {
    size_t i;
    if (!m->identifier || !m->guid || (!m->variables && m->n_variables)) {
        snprintf(why, n, "fmi2Instantiate: the model definition lacks its identifier, GUID or variable table");
        return fmi2Error;
    }
    for (i = 0; i < m->n_variables; i++) {
        const fs_variable *v = &m->variables[i];
        if (!v->name) {
            snprintf(why, n, "fmi2Instantiate: variable %lu of the table has no name", (unsigned long)i);
            return fmi2Error;
        }
        if (i && v->vr <= m->variables[i - 1].vr) {
            snprintf(why, n, "fmi2Instantiate: variable table not sorted by value reference at %s", v->name);
            return fmi2Error;
        }
        if ((unsigned)v->type > FS_STRING || (unsigned)v->causality > FS_INDEPENDENT ||
            v->offset + field_size(v->type) > m->data_size) {
            snprintf(why, n, "fmi2Instantiate: variable %s: bad type, causality or offset", v->name);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    const fs_model *m = &fs_model_definition;
    const char *name = instanceName && instanceName[0] ? instanceName : "?";
    char why[FS_MESSAGE_MAX];
    fs_instance *fi;
    int host_memory = functions && functions->allocateMemory && functions->freeMemory;
    void *(*alloc)(size_t, size_t) = host_memory ? functions->allocateMemory : calloc;
    void (*release)(void *) = host_memory ? functions->freeMemory : free;
    (void)fmuResourceLocation;
    (void)visible;
    if (!functions) return NULL; /* FMI 2.0 requires the callbacks; without them there is no one to tell */
    if (!instanceName || !instanceName[0]) {
        emit(functions, name, fmi2Error, FS_LOG_ERROR, "fmi2Instantiate: missing instance name");
        return NULL;
    }
    if (FAILED(check_table(m, why, sizeof why))) {
        emit(functions, name, fmi2Error, FS_LOG_ERROR, why);
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        snprintf(why, sizeof why, "fmi2Instantiate: %s is a co-simulation FMU only (fmuType %d requested)",
                 m->identifier, (int)fmuType);
        emit(functions, name, fmi2Error, FS_LOG_ERROR, why);
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, m->guid) != 0) {
        snprintf(why, sizeof why, "fmi2Instantiate: GUID %s does not match this binary's %s (%s)",
                 fmuGUID ? fmuGUID : "(NULL)", m->guid, m->identifier);
        emit(functions, name, fmi2Error, FS_LOG_ERROR, why);
        return NULL;
    }
    fi = (fs_instance *)alloc(1, sizeof *fi);
    if (fi) {
        memset(fi, 0, sizeof *fi);
        fi->name = (char *)alloc(strlen(instanceName) + 1, 1);
        fi->data = alloc(1, m->data_size ? m->data_size : 1);
        fi->backup = alloc(1, m->data_size ? m->data_size : 1);
    }
    if (!fi || !fi->name || !fi->data || !fi->backup) {
        if (fi) {
            release(fi->name);
            release(fi->data);
            release(fi->backup);
            release(fi);
        }
        emit(functions, name, fmi2Error, FS_LOG_ERROR, "fmi2Instantiate: out of memory");
        return NULL;
    }
    strcpy(fi->name, instanceName);
    fi->magic = FS_MAGIC;
    fi->model = m;
    fi->callbacks = *functions;
    fi->alloc = alloc;
    fi->release = release;
    fi->log_mask = loggingOn ? ALL_LOGGED : ALWAYS_LOGGED;
    fi->phase = FS_INSTANTIATED;
    apply_start_values(fi);
    return fi;
}

void fmi2FreeInstance(fmi2Component c) {
    fs_instance *fi = (fs_instance *)c;
    if (!fi || fi->magic != FS_MAGIC) return;
    while (fi->states) {
        fs_state *next = fi->states->next;
        fi->release(fi->states);
        fi->states = next;
    }
    fi->release(fi->data);
    fi->release(fi->backup);
    fi->release(fi->name);
    fi->magic = 0;
    fi->release(fi);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    char a[TWIN_NUMBER_CHARS], b[TWIN_NUMBER_CHARS];
    BEGIN("fmi2SetupExperiment", FS_INSTANTIATED);
    (void)toleranceDefined;
    (void)tolerance;
    if (!isfinite(startTime)) return refuse(fi, "fmi2SetupExperiment: start time %s is not finite", number_text(a, startTime));
    if (stopTimeDefined && !(isfinite(stopTime) && stopTime >= startTime))
        return refuse(fi, "fmi2SetupExperiment: stop time %s s must be finite and not before the start time %s s",
                      number_text(a, stopTime), number_text(b, startTime));
    fi->time = fi->start_time = startTime;
    fi->stop_time_defined = stopTimeDefined != fmi2False;
    fi->stop_time = stopTimeDefined ? stopTime : 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    BEGIN("fmi2EnterInitializationMode", FS_INSTANTIATED);
    fi->phase = FS_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    fmi2Status status = fmi2OK;
    BEGIN("fmi2ExitInitializationMode", FS_INITIALIZATION);
    if (FAILED(check_all(fi, "fmi2ExitInitializationMode", fi->data))) return fmi2Error;
    memcpy(fi->backup, fi->data, fi->model->data_size);
    if (fi->model->initialize) status = fi->model->initialize(fi);
    if (FAILED(status)) {
        /* stay in initialization mode with the values as they were: the host may correct them */
        memcpy(fi->data, fi->backup, fi->model->data_size);
        if (status == fmi2Fatal) fi->phase = FS_ERROR;
        return fmi2Error;
    }
    fi->phase = FS_STEP_COMPLETE;
    return status;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    BEGIN("fmi2Terminate", FS_STEP_COMPLETE | FS_STEP_FAILED);
    fi->phase = FS_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    BEGIN("fmi2Reset", ANY_PHASE);
    apply_start_values(fi);
    fi->time = fi->start_time = fi->stop_time = 0.0;
    fi->stop_time_defined = fmi2False;
    fi->phase = FS_INSTANTIATED;
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    return get_values(c, "fmi2GetReal", FS_REAL, vr, nvr, value);
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    return get_values(c, "fmi2GetInteger", FS_INTEGER, vr, nvr, value);
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    return get_values(c, "fmi2GetBoolean", FS_BOOLEAN, vr, nvr, value);
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    return get_values(c, "fmi2GetString", FS_STRING, vr, nvr, value);
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    return set_values(c, "fmi2SetReal", FS_REAL, vr, nvr, value);
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    return set_values(c, "fmi2SetInteger", FS_INTEGER, vr, nvr, value);
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    return set_values(c, "fmi2SetBoolean", FS_BOOLEAN, vr, nvr, value);
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    return set_values(c, "fmi2SetString", FS_STRING, vr, nvr, value);
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    fs_state *s;
    BEGIN("fmi2GetFMUstate", ANY_PHASE & ~FS_ERROR);
    if (!FMUstate) return refuse(fi, "fmi2GetFMUstate: NULL state pointer");
    if (*FMUstate) {
        fs_state **p = find_state(fi, *FMUstate);
        if (!p) return refuse(fi, "fmi2GetFMUstate: %p is not a state of this instance", *FMUstate);
        s = *p;
    } else if (!(s = new_state(fi))) {
        return refuse(fi, "fmi2GetFMUstate: out of memory");
    }
    s->phase = fi->phase;
    s->time = fi->time;
    s->start_time = fi->start_time;
    s->stop_time = fi->stop_time;
    s->stop_time_defined = fi->stop_time_defined;
    memcpy(s->data, fi->data, fi->model->data_size);
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    fs_state **p;
    BEGIN("fmi2SetFMUstate", ANY_PHASE);
    if (!FMUstate) return refuse(fi, "fmi2SetFMUstate: NULL state");
    if (!(p = find_state(fi, FMUstate))) return refuse(fi, "fmi2SetFMUstate: %p is not a state of this instance", FMUstate);
    fi->phase = (*p)->phase;
    fi->time = (*p)->time;
    fi->start_time = (*p)->start_time;
    fi->stop_time = (*p)->stop_time;
    fi->stop_time_defined = (*p)->stop_time_defined;
    memcpy(fi->data, (*p)->data, fi->model->data_size);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    fs_state **p, *s;
    BEGIN("fmi2FreeFMUstate", ANY_PHASE);
    if (!FMUstate) return refuse(fi, "fmi2FreeFMUstate: NULL state pointer");
    if (!*FMUstate) return fmi2OK;
    if (!(p = find_state(fi, *FMUstate))) return refuse(fi, "fmi2FreeFMUstate: %p is not a state of this instance", *FMUstate);
    s = *p;
    *p = s->next;
    fi->release(s);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    BEGIN("fmi2SerializedFMUstateSize", ANY_PHASE);
    if (!size) return refuse(fi, "fmi2SerializedFMUstateSize: NULL size pointer");
    if (!FMUstate || !find_state(fi, FMUstate))
        return refuse(fi, "fmi2SerializedFMUstateSize: %p is not a state of this instance", FMUstate);
    *size = serialized_size(fi);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    unsigned char *blob = (unsigned char *)serializedState, *p;
    char field[FS_NAME_FIELD];
    uint32_t version = FS_STATE_VERSION, header = FS_STATE_HEADER, phase, crc = 0;
    uint64_t payload;
    fs_state **found;
    const fs_state *s;
    BEGIN("fmi2SerializeFMUstate", ANY_PHASE);
    if (!FMUstate || !(found = find_state(fi, FMUstate)))
        return refuse(fi, "fmi2SerializeFMUstate: %p is not a state of this instance", FMUstate);
    if (!blob) return refuse(fi, "fmi2SerializeFMUstate: NULL buffer");
    if (size < serialized_size(fi))
        return refuse(fi, "fmi2SerializeFMUstate: buffer of %lu bytes, %lu needed", (unsigned long)size,
                      (unsigned long)serialized_size(fi));
    s = *found;
    payload = FS_STATE_CLOCK + fi->model->data_size;
    phase = (uint32_t)s->phase;
    p = put_bytes(blob, FS_STATE_MAGIC, 8);
    p = put_bytes(p, &version, 4);
    p = put_bytes(p, &header, 4);
    name_field(field, fi->model->identifier);
    p = put_bytes(p, field, FS_NAME_FIELD);
    name_field(field, fi->model->guid);
    p = put_bytes(p, field, FS_NAME_FIELD);
    p = put_bytes(p, &payload, 8);
    p = put_bytes(p, &crc, 4);
    p = put_bytes(p, &phase, 4);
    p = put_bytes(p, &s->time, 8);
    p = put_bytes(p, &s->start_time, 8);
    p = put_bytes(p, &s->stop_time, 8);
    p = put_bytes(p, &s->stop_time_defined, 4);
    put_bytes(p, s->data, fi->model->data_size);
    crc = blob_crc(blob, serialized_size(fi));
    memcpy(blob + FS_CRC_OFFSET, &crc, 4);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    static const char *const where = "fmi2DeSerializeFMUstate";
    const unsigned char *blob = (const unsigned char *)serializedState, *p;
    char identifier[FS_NAME_FIELD], guid[FS_NAME_FIELD], expected[FS_NAME_FIELD];
    uint32_t version, header, phase, crc;
    uint64_t payload;
    fmi2Real clock[3];
    fmi2Boolean stop_defined;
    fs_state *s;
    BEGIN("fmi2DeSerializeFMUstate", ANY_PHASE);
    if (!FMUstate) return refuse(fi, "%s: NULL state pointer", where);
    if (*FMUstate && !find_state(fi, *FMUstate)) return refuse(fi, "%s: %p is not a state of this instance", where, *FMUstate);
    if (!blob) return refuse(fi, "%s: NULL buffer", where);
    if (size < FS_STATE_HEADER || memcmp(blob, FS_STATE_MAGIC, 8) != 0)
        return refuse(fi, "%s: not a serialized FMU state of this plumbing (%lu bytes, no " FS_STATE_MAGIC " header)",
                      where, (unsigned long)size);
    p = get(blob + 8, &version, 4);
    p = get(p, &header, 4);
    if (version != FS_STATE_VERSION || header != FS_STATE_HEADER)
        return refuse(fi, "%s: serialized-state format version %lu (header %lu bytes), this FMU reads version %u",
                      where, (unsigned long)version, (unsigned long)header, FS_STATE_VERSION);
    p = get(p, identifier, FS_NAME_FIELD);
    p = get(p, guid, FS_NAME_FIELD);
    identifier[FS_NAME_FIELD - 1] = guid[FS_NAME_FIELD - 1] = '\0';
    name_field(expected, fi->model->guid);
    if (strcmp(identifier, fi->model->identifier) != 0 || memcmp(guid, expected, FS_NAME_FIELD) != 0)
        return refuse(fi, "%s: the state belongs to model %s, GUID %s, not to %s, GUID %s", where, identifier, guid,
                      fi->model->identifier, fi->model->guid);
    p = get(p, &payload, 8);
    if (payload != FS_STATE_CLOCK + fi->model->data_size || size != serialized_size(fi))
        return refuse(fi, "%s: %lu bytes with a payload of %lu, expected %lu bytes", where, (unsigned long)size,
                      (unsigned long)payload, (unsigned long)serialized_size(fi));
    p = get(p, &crc, 4);
    if (crc != blob_crc(blob, size)) return refuse(fi, "%s: checksum mismatch: the serialized state is corrupt", where);
    p = get(p, &phase, 4);
    p = get(p, clock, sizeof clock);
    p = get(p, &stop_defined, 4);
    if (phase == FS_ERROR || !(phase & (ANY_PHASE & ~FS_ERROR)) || (phase & (phase - 1)) || !isfinite(clock[0]) ||
        !isfinite(clock[1]) || !isfinite(clock[2]))
        return refuse(fi, "%s: the serialized state holds an invalid phase or time", where);
    if (FAILED(check_all(fi, where, p))) return fmi2Error;
    if (fi->model->check_state) {
        /* an aligned copy for the model (the payload sits at an odd offset of the blob); the backup is free
         * outside a step or an initialization */
        memcpy(fi->backup, p, fi->model->data_size);
        if (FAILED(fi->model->check_state(fi, fi->backup, (fs_phase)phase))) return fmi2Error;
    }
    if (*FMUstate) s = (fs_state *)*FMUstate;
    else if (!(s = new_state(fi))) return refuse(fi, "%s: out of memory", where);
    s->phase = (fs_phase)phase;
    s->time = clock[0];
    s->start_time = clock[1];
    s->stop_time = clock[2];
    s->stop_time_defined = stop_defined != fmi2False;
    memcpy(s->data, p, fi->model->data_size);
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    BEGIN("fmi2GetDirectionalDerivative", ANY_PHASE);
    (void)vUnknown_ref, (void)nUnknown, (void)vKnown_ref, (void)nKnown, (void)dvKnown, (void)dvUnknown;
    return refuse(fi, "fmi2GetDirectionalDerivative: not provided (providesDirectionalDerivative is false)");
}

/* ---- FMI functions: co-simulation ------------------------------------------------------------------- */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    BEGIN("fmi2SetRealInputDerivatives", ANY_PHASE);
    (void)vr, (void)nvr, (void)order, (void)value;
    return refuse(fi, "fmi2SetRealInputDerivatives: not supported (canInterpolateInputs is false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    BEGIN("fmi2GetRealOutputDerivatives", ANY_PHASE);
    (void)vr, (void)nvr, (void)order, (void)value;
    return refuse(fi, "fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder is 0)");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    fmi2Real t = currentCommunicationPoint, h = communicationStepSize;
    char a[TWIN_NUMBER_CHARS], b[TWIN_NUMBER_CHARS];
    fmi2Status status;
    BEGIN("fmi2DoStep", FS_STEP_COMPLETE);
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!isfinite(h) || !(h > 0.0))
        return refuse(fi, "fmi2DoStep at t = %s s: communication step size %s s must be finite and positive",
                      number_text(a, t), number_text(b, h));
    /* The host may compute t as t0 + k h while the FMU adds h: allow a few roundings, not a lost step. */
    if (!isfinite(t) || !(fabs(t - fi->time) <= 1e-6 * h + 8 * DBL_EPSILON * fabs(t)))
        return refuse(fi, "fmi2DoStep: communication point t = %s s is not the FMU's time %s s", number_text(a, t),
                      number_text(b, fi->time));
    if (fi->stop_time_defined && t + h > fi->stop_time + 1e-6 * h + 8 * DBL_EPSILON * fabs(fi->stop_time))
        return refuse(fi, "fmi2DoStep at t = %s s: the step ends after the stop time %s s", number_text(a, t),
                      number_text(b, fi->stop_time));
    memcpy(fi->backup, fi->data, fi->model->data_size);
    status = fi->model->step ? fi->model->step(fi, t, h) : fmi2OK;
    if (!FAILED(status)) {
        fi->time = t + h;
        return status;
    }
    memcpy(fi->data, fi->backup, fi->model->data_size);
    if (status == fmi2Discard) {
        fi->phase = FS_STEP_FAILED;
        return fmi2Discard;
    }
    if (status != fmi2Error) fi->phase = FS_ERROR; /* fatal, pending or garbage from the model */
    return fmi2Error;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    BEGIN("fmi2CancelStep", ANY_PHASE);
    return refuse(fi, "fmi2CancelStep: no step in progress (this FMU steps synchronously)");
}

/* Status inquiries: fmi2Discard where the information does not exist (FMI 2.0, section 4.2.3).  The Real
 * getter answers fmi2LastSuccessfulTime into last_time, the Boolean one fmi2Terminated into terminated. */
static fmi2Status get_status(fmi2Component c, const char *function, fmi2StatusKind s, const void *value,
                             fmi2Real *last_time, fmi2Boolean *terminated) {
    BEGIN(function, STATUS_PHASES);
    if (!value) return refuse(fi, "%s: NULL value pointer", function);
    if (s != fmi2DoStepStatus && s != fmi2PendingStatus && s != fmi2LastSuccessfulTime && s != fmi2Terminated)
        return refuse(fi, "%s: unknown status kind %d", function, (int)s);
    if (last_time && s == fmi2LastSuccessfulTime) return *last_time = fi->time, fmi2OK;
    if (terminated && s == fmi2Terminated) return *terminated = fmi2False, fmi2OK; /* never asks to end */
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    return get_status(c, "fmi2GetStatus", s, value, NULL, NULL);
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    return get_status(c, "fmi2GetRealStatus", s, value, value, NULL);
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    return get_status(c, "fmi2GetIntegerStatus", s, value, NULL, NULL);
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    return get_status(c, "fmi2GetBooleanStatus", s, value, NULL, value);
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    return get_status(c, "fmi2GetStringStatus", s, value, NULL, NULL);
}
