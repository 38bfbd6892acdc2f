/*
 * fmi2_shim.c -- every FMI 2.0 co-simulation entry point of VirtualKCRig.
 *
 * The model (model_api.h) never sees FMI. This file owns the instance, the
 * call-sequence state machine, the logger, value-reference checks, start values
 * and the FMU state. Only the fmi2* functions are exported (FMI2_Export gives
 * them default visibility; everything else is built with -fvisibility=hidden).
 *
 * Every entry point follows one pattern: the status starts at fmi2OK, each
 * check keeps the worst status seen (CHECK), a status worse than fmi2Warning
 * jumps to the single exit `done`, and finish() moves the instance into the
 * error phase when the call ends in fmi2Error. From the error phase only the
 * getters, fmi2SetFMUstate, fmi2Reset and fmi2FreeInstance are accepted.
 *
 * No global mutable state: several instances are independent.
 */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "model_api.h"

#define KC_PATH_CAPACITY 4096
#define KC_MESSAGE_CAPACITY 2048

/* Phases of the FMI 2.0 co-simulation state machine (bit flags so calls can list allowed sets). */
typedef enum KcPhase {
    PHASE_INSTANTIATED = 1 << 0,
    PHASE_INITIALIZATION_MODE = 1 << 1,
    PHASE_STEP_COMPLETE = 1 << 2,
    PHASE_STEP_DISCARDED = 1 << 3, /* last fmi2DoStep returned fmi2Discard; time unchanged, retry allowed */
    PHASE_TERMINATED = 1 << 4,
    PHASE_ERROR = 1 << 5
} KcPhase;

#define PHASES_ANY                                                                                     \
    (PHASE_INSTANTIATED | PHASE_INITIALIZATION_MODE | PHASE_STEP_COMPLETE | PHASE_STEP_DISCARDED |      \
     PHASE_TERMINATED | PHASE_ERROR)
#define PHASES_STEPPING (PHASE_STEP_COMPLETE | PHASE_STEP_DISCARDED)
#define PHASES_SET (PHASE_INSTANTIATED | PHASE_INITIALIZATION_MODE | PHASES_STEPPING)
#define PHASES_BEFORE_INIT_END (PHASE_INSTANTIATED | PHASE_INITIALIZATION_MODE)

typedef struct KcInstance {
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment environment;
    char *instance_name;
    char resource_dir[KC_PATH_CAPACITY]; /* plain path of resources/, "" when unknown */
    KcPhase phase;
    int log_enabled[KC_N_LOG_CATEGORIES];
    double time;
    double start_time;
    double stop_time;
    int stop_time_defined;
    KcLog log; /* handed to the model; ctx points back to this instance */
    KcMemory mem;   /* the host's allocateMemory and freeMemory: every block of the instance comes from them */
    KcModel *model; /* one block of `capacity` bytes, at least kc_model_size(model) (a reset model keeps its block) */
    size_t capacity;
} KcInstance;

/* FMU state in memory: this header, then the model bytes at STATE_MODEL_OFFSET. */
#define STATE_MAGIC 0x4B435253u /* "KCRS" */
typedef struct KcSavedState {
    unsigned magic;
    KcPhase phase;
    double time;
    double start_time;
    double stop_time;
    int stop_time_defined;
    size_t capacity;   /* room for model bytes after the header */
    size_t model_size; /* bytes of the model it holds: kc_model_state_size, at most capacity */
} KcSavedState;
#define STATE_MODEL_OFFSET ((sizeof(KcSavedState) + 15u) & ~(size_t)15u)

/* Serialized FMU state layout (native byte order; the GUID check rejects a state of another build, see
 * docs/model.md; check_restorable refuses a damaged one). */
#define SER_MAGIC "KCRIGFS1"
#define SER_MAGIC_LEN 8
#define SER_GUID_LEN 40
#define SER_OFF_GUID 8
#define SER_OFF_MODEL_SIZE 48 /* uint64 */
#define SER_OFF_PHASE 56      /* int32 */
#define SER_OFF_STOP_DEFINED 60 /* int32 */
#define SER_OFF_TIME 64       /* double */
#define SER_OFF_START_TIME 72 /* double */
#define SER_OFF_STOP_TIME 80  /* double */
#define SER_HEADER_LEN 88

typedef char kc_guid_fits_serialized_header[(sizeof(KC_MODEL_GUID) <= SER_GUID_LEN) ? 1 : -1];

/* ---------------------------------------------------------------------------------------------- */
/* Logging                                                                                        */

static int category_of(fmi2Status status) {
    switch (status) {
    case fmi2OK:
        return KC_LOG_CATEGORY_ALL;
    case fmi2Warning:
        return KC_LOG_CATEGORY_WARNING;
    case fmi2Discard:
        return KC_LOG_CATEGORY_DISCARD;
    default:
        return KC_LOG_CATEGORY_ERROR;
    }
}

/* The FMI logger formats its message like printf: double every '%' so text is shown as written. */
static void emit_raw(fmi2CallbackLogger logger, fmi2ComponentEnvironment env, const char *instance_name,
                     fmi2Status status, const char *message) {
    char escaped[2 * KC_MESSAGE_CAPACITY];
    size_t j = 0;
    size_t i;
    if (!logger) {
        return;
    }
    for (i = 0; message[i] != '\0' && j + 2 < sizeof escaped; i++) {
        if (message[i] == '%') {
            escaped[j++] = '%';
        }
        escaped[j++] = message[i];
    }
    escaped[j] = '\0';
    logger(env, instance_name ? instance_name : "?", status, kc_log_categories[category_of(status)], escaped);
}

static void format_message(char *buf, size_t len, const char *fmt, va_list args) {
    int n = vsnprintf(buf, len, fmt, args);
    if (n < 0) {
        snprintf(buf, len, "(message could not be formatted: %s)", fmt);
    } else if ((size_t)n >= len && len > 4) {
        memcpy(buf + len - 4, "...", 4);
    }
}

#if defined(__GNUC__)
static void log_raw(fmi2CallbackLogger logger, fmi2ComponentEnvironment env, const char *instance_name,
                    fmi2Status status, const char *fmt, ...) __attribute__((format(printf, 5, 6)));
static void shim_log(const KcInstance *inst, fmi2Status status, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
#endif

static void log_raw(fmi2CallbackLogger logger, fmi2ComponentEnvironment env, const char *instance_name,
                    fmi2Status status, const char *fmt, ...) {
    char buf[KC_MESSAGE_CAPACITY];
    va_list args;
    va_start(args, fmt);
    format_message(buf, sizeof buf, fmt, args);
    va_end(args);
    emit_raw(logger, env, instance_name, status, buf);
}

static void shim_log(const KcInstance *inst, fmi2Status status, const char *fmt, ...) {
    char buf[KC_MESSAGE_CAPACITY];
    va_list args;
    if (!inst || !inst->log_enabled[category_of(status)]) {
        return;
    }
    va_start(args, fmt);
    format_message(buf, sizeof buf, fmt, args);
    va_end(args);
    emit_raw(inst->logger, inst->environment, inst->instance_name, status, buf);
}

static fmi2Status status_of_model(int rc) {
    if (rc == KC_OK) {
        return fmi2OK;
    }
    if (rc == KC_WARNING) {
        return fmi2Warning;
    }
    if (rc == KC_DISCARD) {
        return fmi2Discard;
    }
    return fmi2Error;
}

static void model_emit(void *ctx, int status, const char *message) {
    shim_log((const KcInstance *)ctx, status_of_model(status), "%s", message ? message : "(null)");
}

void kc_log(const KcLog *log, int status, const char *fmt, ...) {
    char buf[KC_MESSAGE_CAPACITY];
    va_list args;
    if (!log || !log->emit || !fmt) {
        return;
    }
    va_start(args, fmt);
    format_message(buf, sizeof buf, fmt, args);
    va_end(args);
    log->emit(log->ctx, status, buf);
}

/* ---------------------------------------------------------------------------------------------- */
/* URI to path                                                                                    */

static int ascii_lower(int ch) {
    return (ch >= 'A' && ch <= 'Z') ? ch - 'A' + 'a' : ch;
}

static int is_alpha(int ch) {
    return (ch >= 'A' && ch <= 'Z') || (ch >= 'a' && ch <= 'z');
}

static int is_digit(int ch) {
    return ch >= '0' && ch <= '9';
}

static int hex_value(int ch) {
    if (is_digit(ch)) {
        return ch - '0';
    }
    ch = ascii_lower(ch);
    if (ch >= 'a' && ch <= 'f') {
        return ch - 'a' + 10;
    }
    return -1;
}

/* Length of an RFC 3986 scheme followed by ':' at the start of s (0 if none). One letter is a drive. */
static size_t scheme_length(const char *s) {
    size_t n = 0;
    if (!is_alpha((unsigned char)s[0])) {
        return 0;
    }
    while (is_alpha((unsigned char)s[n]) || is_digit((unsigned char)s[n]) || s[n] == '+' || s[n] == '-' ||
           s[n] == '.') {
        n++;
    }
    return (s[n] == ':' && n >= 2) ? n : 0;
}

static int prefix_equal_nocase(const char *s, const char *prefix, size_t n) {
    size_t i;
    for (i = 0; i < n; i++) {
        if (s[i] == '\0' || ascii_lower((unsigned char)s[i]) != ascii_lower((unsigned char)prefix[i])) {
            return 0;
        }
    }
    return 1;
}

/* Appends the percent-decoded s[0..n) to out at *pos. */
static int append_decoded(const char *s, size_t n, char *out, size_t outlen, size_t *pos) {
    size_t i = 0;
    while (i < n) {
        int ch = (unsigned char)s[i];
        if (ch == '%') {
            int hi = (i + 1 < n) ? hex_value((unsigned char)s[i + 1]) : -1;
            int lo = (i + 2 < n) ? hex_value((unsigned char)s[i + 2]) : -1;
            if (hi < 0 || lo < 0 || (hi == 0 && lo == 0)) {
                return -1;
            }
            ch = hi * 16 + lo;
            i += 3;
        } else {
            i++;
        }
        if (*pos + 1 >= outlen) {
            return -1;
        }
        out[(*pos)++] = (char)ch;
    }
    out[*pos] = '\0';
    return 0;
}

int kc_uri_to_path(const char *uri, char *out, size_t outlen) {
    size_t pos = 0;
    size_t scheme;
    const char *p;
    const char *end;
    if (!uri || !out || outlen == 0) {
        return -1;
    }
    out[0] = '\0';
    if (uri[0] == '\0') {
        return -1;
    }
    scheme = scheme_length(uri);
    if (scheme == 0) { /* plain path: copied as it is */
        size_t n = strlen(uri);
        if (n + 1 > outlen) {
            return -1;
        }
        memcpy(out, uri, n + 1);
        return 0;
    }
    if (scheme != 4 || !prefix_equal_nocase(uri, "file", 4)) {
        return -1;
    }
    p = uri + 5;
    end = p + strcspn(p, "?#");
    if (p[0] == '/' && p[1] == '/') {
        const char *authority = p + 2;
        const char *slash = authority;
        while (slash < end && *slash != '/') {
            slash++;
        }
        if (slash != authority && !((size_t)(slash - authority) == 9 && prefix_equal_nocase(authority, "localhost", 9))) {
            /* file://server/share/x: a UNC path //server/share/x */
            if (outlen < 3) {
                return -1;
            }
            out[pos++] = '/';
            out[pos++] = '/';
            if (append_decoded(authority, (size_t)(slash - authority), out, outlen, &pos) != 0) {
                return -1;
            }
        }
        p = slash;
    }
    if (p >= end || *p != '/') {
        return -1;
    }
    if (append_decoded(p, (size_t)(end - p), out, outlen, &pos) != 0) {
        return -1;
    }
    /* "/C:/x" (from file:///C:/x) is the Windows path "C:/x". */
    if (out[0] == '/' && is_alpha((unsigned char)out[1]) && out[2] == ':' && (out[3] == '/' || out[3] == '\0')) {
        memmove(out, out + 1, strlen(out + 1) + 1);
    }
    return 0;
}

/* ---------------------------------------------------------------------------------------------- */
/* Status ladder and call sequence                                                                */

#define CHECK(expr)                                                                                    \
    do {                                                                                               \
        status = worse(status, (expr));                                                                \
        if (status > fmi2Warning) {                                                                    \
            goto done;                                                                                 \
        }                                                                                              \
    } while (0)

static fmi2Status worse(fmi2Status a, fmi2Status b) {
    return (b > a) ? b : a;
}

static const char *phase_name(KcPhase phase) {
    switch (phase) {
    case PHASE_INSTANTIATED:
        return "instantiated";
    case PHASE_INITIALIZATION_MODE:
        return "initializationMode";
    case PHASE_STEP_COMPLETE:
        return "stepComplete";
    case PHASE_STEP_DISCARDED:
        return "stepDiscarded";
    case PHASE_TERMINATED:
        return "terminated";
    case PHASE_ERROR:
        return "error";
    }
    return "unknown";
}

static int phase_is_valid(int phase) {
    return phase == PHASE_INSTANTIATED || phase == PHASE_INITIALIZATION_MODE || phase == PHASE_STEP_COMPLETE ||
           phase == PHASE_STEP_DISCARDED || phase == PHASE_TERMINATED || phase == PHASE_ERROR;
}

static void phase_list(unsigned allowed, char *buf, size_t len) {
    unsigned bit;
    size_t used = 0;
    buf[0] = '\0';
    for (bit = 1; bit <= PHASE_ERROR; bit <<= 1) {
        if (allowed & bit) {
            int n = snprintf(buf + used, len - used, "%s%s", used ? ", " : "", phase_name((KcPhase)bit));
            if (n < 0 || (size_t)n >= len - used) {
                return;
            }
            used += (size_t)n;
        }
    }
}

static fmi2Status check_phase(const KcInstance *inst, unsigned allowed, const char *fn) {
    char expected[160];
    if (inst->phase & allowed) {
        return fmi2OK;
    }
    phase_list(allowed, expected, sizeof expected);
    if (inst->phase == PHASE_ERROR) {
        shim_log(inst, fmi2Error,
                 "%s: refused: the instance is in the error state after an earlier error "
                 "(expected state: %s); call fmi2Reset or fmi2SetFMUstate first",
                 fn, expected);
    } else {
        shim_log(inst, fmi2Error, "%s: illegal call sequence: expected state %s, got %s", fn, expected,
                 phase_name(inst->phase));
    }
    return fmi2Error;
}

static fmi2Status finish(KcInstance *inst, fmi2Status status) {
    if (inst && status >= fmi2Error) {
        inst->phase = PHASE_ERROR;
    }
    return status;
}

static fmi2Status check_pointer(const KcInstance *inst, const char *fn, const char *arg, const void *p) {
    if (p) {
        return fmi2OK;
    }
    shim_log(inst, fmi2Error, "%s: expected a non-NULL pointer for argument %s, got NULL", fn, arg);
    return fmi2Error;
}

static fmi2Status check_arrays(const KcInstance *inst, const char *fn, size_t nvr, const void *vr,
                               const void *value) {
    if (nvr == 0) {
        return fmi2OK;
    }
    if (check_pointer(inst, fn, "vr[]", vr) != fmi2OK) {
        return fmi2Error;
    }
    return check_pointer(inst, fn, "value[]", value);
}

static fmi2Status check_vr(const KcInstance *inst, const char *fn, const char *type, size_t i,
                           fmi2ValueReference vr, size_t count) {
    if (vr < count) {
        return fmi2OK;
    }
    shim_log(inst, fmi2Error, "%s: vr[%lu] = %u is not a %s value reference: expected 0..%lu", fn,
             (unsigned long)i, (unsigned)vr, type, (unsigned long)(count - 1));
    return fmi2Error;
}

/* Causality and variability rules of fmi2Set*: parameters before the end of initialization (tunable
 * ones also while stepping), inputs at any time, nothing else. */
static fmi2Status check_settable(const KcInstance *inst, const char *fn, const char *name, KcCausality causality,
                                 KcVariability variability) {
    unsigned allowed;
    if (causality == KC_CAUSALITY_INPUT) {
        allowed = PHASES_SET;
    } else if (causality == KC_CAUSALITY_PARAMETER) {
        allowed = (variability == KC_VARIABILITY_TUNABLE) ? PHASES_SET : PHASES_BEFORE_INIT_END;
    } else {
        shim_log(inst, fmi2Error, "%s: cannot set '%s': it is %s; expected a parameter or an input", fn, name,
                 causality == KC_CAUSALITY_OUTPUT                  ? "an output"
                 : causality == KC_CAUSALITY_CALCULATED_PARAMETER ? "a calculated parameter"
                                                                   : "a local variable");
        return fmi2Error;
    }
    if (inst->phase & allowed) {
        return fmi2OK;
    }
    if (causality == KC_CAUSALITY_PARAMETER) {
        shim_log(inst, fmi2Error,
                 "%s: cannot set parameter '%s' (variability %s) in state %s: expected a call before "
                 "fmi2ExitInitializationMode",
                 fn, name, variability == KC_VARIABILITY_TUNABLE ? "tunable" : "fixed", phase_name(inst->phase));
    } else {
        shim_log(inst, fmi2Error, "%s: cannot set input '%s' in state %s", fn, name, phase_name(inst->phase));
    }
    return fmi2Error;
}

/* ---------------------------------------------------------------------------------------------- */
/* Start values and reset                                                                         */

static fmi2Status write_start_values(const KcInstance *inst, KcValues *v) {
    size_t i;
    for (i = 0; i < KC_N_REAL; i++) {
        v->real[i] = kc_real_vars[i].has_start ? kc_real_vars[i].start : 0.0;
    }
    for (i = 0; i < KC_N_INTEGER; i++) {
        v->integer[i] = kc_integer_vars[i].has_start ? kc_integer_vars[i].start : 0;
    }
    for (i = 0; i < KC_N_BOOLEAN; i++) {
        v->boolean[i] = kc_boolean_vars[i].has_start ? kc_boolean_vars[i].start : 0;
    }
    for (i = 0; i < KC_N_STRING; i++) {
        size_t n = strlen(kc_string_vars[i].start);
        if (n >= KC_STRING_CAPACITY) {
            shim_log(inst, fmi2Error, "start value of '%s' has %lu characters: expected fewer than %d",
                     kc_string_vars[i].name, (unsigned long)n, KC_STRING_CAPACITY);
            return fmi2Error;
        }
        memcpy(v->string[i], kc_string_vars[i].start, n + 1);
    }
    return fmi2OK;
}

static fmi2Status reset_instance(KcInstance *inst) {
    /* Only the state: the rest of the model (scratch, unused room) is never read before it is written. */
    memset(inst->model, 0, kc_model_state_size(inst->model));
    if (write_start_values(inst, kc_model_values(inst->model)) != fmi2OK) {
        return fmi2Error;
    }
    kc_model_reset(inst->model);
    inst->phase = PHASE_INSTANTIATED;
    inst->time = 0.0;
    inst->start_time = 0.0;
    inst->stop_time = 0.0;
    inst->stop_time_defined = 0;
    return fmi2OK;
}

static void free_instance(KcInstance *inst) {
    if (!inst) {
        return;
    }
    KcMemory mem = inst->mem;
    mem.release(inst->model);
    mem.release(inst->instance_name);
    mem.release(inst);
}

/* ---------------------------------------------------------------------------------------------- */
/* Common functions                                                                               */

const char *fmi2GetTypesPlatform(void) {
    return fmi2TypesPlatform;
}

const char *fmi2GetVersion(void) {
    return fmi2Version;
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    KcInstance *inst = (KcInstance *)c;
    fmi2Status status = fmi2OK;
    size_t i;
    int k;
    int found;
    if (!inst) {
        return fmi2Error;
    }
    CHECK(check_phase(inst, PHASES_ANY, "fmi2SetDebugLogging"));
    if (nCategories == 0) {
        for (k = 0; k < KC_N_LOG_CATEGORIES; k++) {
            inst->log_enabled[k] = loggingOn ? 1 : 0;
        }
        goto done;
    }
    CHECK(check_pointer(inst, "fmi2SetDebugLogging", "categories[]", categories));
    for (i = 0; i < nCategories; i++) {
        found = 0;
        if (!categories[i]) {
            shim_log(inst, fmi2Error, "fmi2SetDebugLogging: categories[%lu] is NULL", (unsigned long)i);
            CHECK(fmi2Error);
        }
        for (k = 0; k < KC_N_LOG_CATEGORIES; k++) {
            if (strcmp(categories[i], kc_log_categories[k]) == 0) {
                inst->log_enabled[k] = loggingOn ? 1 : 0;
                found = 1;
            }
        }
        if (!found) {
            shim_log(inst, fmi2Error,
                     "fmi2SetDebugLogging: unknown log category '%s' (categories[%lu]): expected one of "
                     "logStatusWarning, logStatusDiscard, logStatusError, logAll",
                     categories[i], (unsigned long)i);
            CHECK(fmi2Error);
        }
    }
done:
    return finish(inst, status);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    KcInstance *inst = NULL;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
    char resource_dir[KC_PATH_CAPACITY];
    KcMemory mem;
    size_t n;
    int k;
    (void)visible;
    if (!functions) {
        return NULL;
    }
    logger = functions->logger;
    env = functions->componentEnvironment;
    if (!instanceName || instanceName[0] == '\0') {
        log_raw(logger, env, "?", fmi2Error, "fmi2Instantiate: expected a non-empty instance name, got %s",
                instanceName ? "\"\"" : "NULL");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        log_raw(logger, env, instanceName, fmi2Error,
                "fmi2Instantiate: expected fmuType fmi2CoSimulation (%d), got %d: %s supports co-simulation only",
                (int)fmi2CoSimulation, (int)fmuType, KC_MODEL_IDENTIFIER);
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, KC_MODEL_GUID) != 0) {
        log_raw(logger, env, instanceName, fmi2Error,
                "fmi2Instantiate: wrong GUID: expected %s (the GUID this binary was built with), got %s; "
                "modelDescription.xml and binary do not belong together",
                KC_MODEL_GUID, fmuGUID ? fmuGUID : "NULL");
        return NULL;
    }
    resource_dir[0] = '\0';
    if (fmuResourceLocation && fmuResourceLocation[0] != '\0') {
        if (kc_uri_to_path(fmuResourceLocation, resource_dir, sizeof resource_dir) != 0) {
            log_raw(logger, env, instanceName, fmi2Error,
                    "fmi2Instantiate: expected fmuResourceLocation to be a file: URI or a path (at most %d "
                    "characters), got '%s'",
                    KC_PATH_CAPACITY - 1, fmuResourceLocation);
            return NULL;
        }
        n = strlen(resource_dir);
        while (n > 1 && resource_dir[n - 1] == '/' && !(n == 3 && resource_dir[1] == ':')) {
            resource_dir[--n] = '\0';
        }
    }
    if (kc_model_size(NULL) < sizeof(KcValues)) {
        log_raw(logger, env, instanceName, fmi2Error,
                "fmi2Instantiate: kc_model_size(NULL) = %lu: expected at least sizeof(KcValues) = %lu",
                (unsigned long)kc_model_size(NULL), (unsigned long)sizeof(KcValues));
        return NULL;
    }
    /* FMI 2.0 requires both; a host that passes neither gets the C library's. */
    if (!functions->allocateMemory || !functions->freeMemory) {
        if (functions->allocateMemory || functions->freeMemory) {
            log_raw(logger, env, instanceName, fmi2Error,
                    "fmi2Instantiate: expected both allocateMemory and freeMemory in the callback functions, got one");
            return NULL;
        }
        mem.alloc = calloc;
        mem.release = free;
    } else {
        mem.alloc = functions->allocateMemory;
        mem.release = functions->freeMemory;
    }
    inst = (KcInstance *)mem.alloc(1, sizeof *inst);
    if (inst) {
        inst->mem = mem;
        n = strlen(instanceName);
        inst->instance_name = (char *)mem.alloc(n + 1, 1);
        inst->capacity = kc_model_size(NULL);
        inst->model = (KcModel *)mem.alloc(1, inst->capacity);
        if (inst->instance_name) {
            memcpy(inst->instance_name, instanceName, n + 1);
        }
    }
    if (!inst || !inst->instance_name || !inst->model) {
        log_raw(logger, env, instanceName, fmi2Error, "fmi2Instantiate: out of memory (model of %lu bytes)",
                (unsigned long)kc_model_size(NULL));
        free_instance(inst);
        return NULL;
    }
    inst->logger = logger;
    inst->environment = env;
    memcpy(inst->resource_dir, resource_dir, sizeof resource_dir);
    for (k = 0; k < KC_N_LOG_CATEGORIES; k++) {
        inst->log_enabled[k] = 1;
    }
    inst->log_enabled[KC_LOG_CATEGORY_ALL] = loggingOn ? 1 : 0;
    inst->log.emit = model_emit;
    inst->log.ctx = inst;
    if (reset_instance(inst) != fmi2OK) {
        free_instance(inst);
        return NULL;
    }
    shim_log(inst, fmi2OK, "fmi2Instantiate: %s instantiated, resources at '%s'", KC_MODEL_IDENTIFIER,
             inst->resource_dir);
    return (fmi2Component)inst;
}

void fmi2FreeInstance(fmi2Component c) {
    free_instance((KcInstance *)c);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    KcInstance *inst = (KcInstance *)c;
    fmi2Status status = fmi2OK;
    if (!inst) {
        return fmi2Error;
    }
    CHECK(check_phase(inst, PHASE_INSTANTIATED, "fmi2SetupExperiment"));
    if (!isfinite(startTime)) {
        shim_log(inst, fmi2Error, "fmi2SetupExperiment: expected a finite startTime, got %g", startTime);
        CHECK(fmi2Error);
    }
    if (stopTimeDefined && (!isfinite(stopTime) || stopTime < startTime)) {
        shim_log(inst, fmi2Error, "fmi2SetupExperiment: expected a finite stopTime >= startTime = %.17g, got %.17g",
                 startTime, stopTime);
        CHECK(fmi2Error);
    }
    if (toleranceDefined) {
        shim_log(inst, fmi2OK, "fmi2SetupExperiment: tolerance %g ignored; the model's own parameters set "
                 "the equilibrium tolerance", tolerance);
    }
    inst->start_time = startTime;
    inst->time = startTime;
    inst->stop_time_defined = stopTimeDefined ? 1 : 0;
    inst->stop_time = stopTimeDefined ? stopTime : 0.0;
done:
    return finish(inst, status);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    KcInstance *inst = (KcInstance *)c;
    fmi2Status status = fmi2OK;
    if (!inst) {
        return fmi2Error;
    }
    CHECK(check_phase(inst, PHASE_INSTANTIATED, "fmi2EnterInitializationMode"));
    inst->phase = PHASE_INITIALIZATION_MODE;
done:
    return finish(inst, status);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    KcInstance *inst = (KcInstance *)c;
    fmi2Status status = fmi2OK;
    KcModel *before;
    int rc;
    if (!inst) {
        return fmi2Error;
    }
    CHECK(check_phase(inst, PHASE_INITIALIZATION_MODE, "fmi2ExitInitializationMode"));
    before = inst->model;
    rc = kc_model_initialize(&inst->model, inst->start_time, inst->resource_dir, &inst->log, &inst->mem);
    if (inst->model != before) {
        inst->capacity = kc_model_size(inst->model); /* sized from the vehicle it loaded */
    }
    if (rc != KC_OK && rc != KC_WARNING) {
        shim_log(inst, fmi2Error,
                 "fmi2ExitInitializationMode: model initialization at t = %g failed (model status %d); "
                 "expected KC_OK or KC_WARNING",
                 inst->start_time, rc);
        CHECK(fmi2Error);
    }
    CHECK(status_of_model(rc));
    inst->time = inst->start_time;
    inst->phase = PHASE_STEP_COMPLETE;
done:
    return finish(inst, status);
}

fmi2Status fmi2Terminate(fmi2Component c) {
    KcInstance *inst = (KcInstance *)c;
    fmi2Status status = fmi2OK;
    if (!inst) {
        return fmi2Error;
    }
    CHECK(check_phase(inst, PHASES_STEPPING, "fmi2Terminate"));
    inst->phase = PHASE_TERMINATED;
done:
    return finish(inst, status);
}

fmi2Status fmi2Reset(fmi2Component c) {
    KcInstance *inst = (KcInstance *)c;
    fmi2Status status = fmi2OK;
    if (!inst) {
        return fmi2Error;
    }
    CHECK(reset_instance(inst));
done:
    return finish(inst, status);
}

/* ---------------------------------------------------------------------------------------------- */
/* Getters and setters                                                                            */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    KcInstance *inst = (KcInstance *)c;
    fmi2Status status = fmi2OK;
    const KcValues *v;
    size_t i;
    if (!inst) {
        return fmi2Error;
    }
    CHECK(check_arrays(inst, "fmi2GetReal", nvr, vr, value));
    v = kc_model_values(inst->model);
    for (i = 0; i < nvr; i++) {
        CHECK(check_vr(inst, "fmi2GetReal", "Real", i, vr[i], KC_N_REAL));
        value[i] = v->real[vr[i]];
    }
done:
    return finish(inst, status);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    KcInstance *inst = (KcInstance *)c;
    fmi2Status status = fmi2OK;
    const KcValues *v;
    size_t i;
    if (!inst) {
        return fmi2Error;
    }
    CHECK(check_arrays(inst, "fmi2GetInteger", nvr, vr, value));
    v = kc_model_values(inst->model);
    for (i = 0; i < nvr; i++) {
        CHECK(check_vr(inst, "fmi2GetInteger", "Integer", i, vr[i], KC_N_INTEGER));
        value[i] = v->integer[vr[i]];
    }
done:
    return finish(inst, status);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    KcInstance *inst = (KcInstance *)c;
    fmi2Status status = fmi2OK;
    const KcValues *v;
    size_t i;
    if (!inst) {
        return fmi2Error;
    }
    CHECK(check_arrays(inst, "fmi2GetBoolean", nvr, vr, value));
    v = kc_model_values(inst->model);
    for (i = 0; i < nvr; i++) {
        CHECK(check_vr(inst, "fmi2GetBoolean", "Boolean", i, vr[i], KC_N_BOOLEAN));
        value[i] = v->boolean[vr[i]] ? fmi2True : fmi2False;
    }
done:
    return finish(inst, status);
}

/* The returned pointers point into the instance's model and stay valid until the instance is freed;
 * their text is current until the next call that changes the values. */
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    KcInstance *inst = (KcInstance *)c;
    fmi2Status status = fmi2OK;
    KcValues *v;
    size_t i;
    if (!inst) {
        return fmi2Error;
    }
    CHECK(check_arrays(inst, "fmi2GetString", nvr, vr, value));
    v = kc_model_values(inst->model);
    for (i = 0; i < nvr; i++) {
        CHECK(check_vr(inst, "fmi2GetString", "String", i, vr[i], KC_N_STRING));
        v->string[vr[i]][KC_STRING_CAPACITY - 1] = '\0';
        value[i] = v->string[vr[i]];
    }
done:
    return finish(inst, status);
}

static void format_real_range(char *buf, size_t len, const KcRealVar *var) {
    snprintf(buf, len, "[%.10g, %.10g]%s%s", var->min, var->max, var->unit[0] ? " " : "", var->unit);
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    KcInstance *inst = (KcInstance *)c;
    fmi2Status status = fmi2OK;
    KcValues *v;
    const KcRealVar *var;
    char range[96];
    size_t i;
    if (!inst) {
        return fmi2Error;
    }
    CHECK(check_phase(inst, PHASES_SET, "fmi2SetReal"));
    CHECK(check_arrays(inst, "fmi2SetReal", nvr, vr, value));
    for (i = 0; i < nvr; i++) { /* check everything first: a refused call changes nothing */
        CHECK(check_vr(inst, "fmi2SetReal", "Real", i, vr[i], KC_N_REAL));
        var = &kc_real_vars[vr[i]];
        CHECK(check_settable(inst, "fmi2SetReal", var->name, var->causality, var->variability));
        if (!isfinite(value[i])) {
            format_real_range(range, sizeof range, var); /* only on the error path: this loop is per step */
            shim_log(inst, fmi2Error, "fmi2SetReal: %s = %g is not a finite number: expected a value in %s",
                     var->name, value[i], range);
            CHECK(fmi2Error);
        }
        if (value[i] < var->min || value[i] > var->max) {
            format_real_range(range, sizeof range, var);
            shim_log(inst, fmi2Error, "fmi2SetReal: %s = %.10g is out of range: expected a value in %s", var->name,
                     value[i], range);
            CHECK(fmi2Error);
        }
    }
    v = kc_model_values(inst->model);
    for (i = 0; i < nvr; i++) {
        v->real[vr[i]] = value[i];
    }
done:
    return finish(inst, status);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    KcInstance *inst = (KcInstance *)c;
    fmi2Status status = fmi2OK;
    KcValues *v;
    const KcIntegerVar *var;
    size_t i;
    if (!inst) {
        return fmi2Error;
    }
    CHECK(check_phase(inst, PHASES_SET, "fmi2SetInteger"));
    CHECK(check_arrays(inst, "fmi2SetInteger", nvr, vr, value));
    for (i = 0; i < nvr; i++) {
        CHECK(check_vr(inst, "fmi2SetInteger", "Integer", i, vr[i], KC_N_INTEGER));
        var = &kc_integer_vars[vr[i]];
        CHECK(check_settable(inst, "fmi2SetInteger", var->name, var->causality, var->variability));
        if (value[i] < var->min || value[i] > var->max) {
            shim_log(inst, fmi2Error, "fmi2SetInteger: %s = %d is out of range: expected an integer in [%d, %d]",
                     var->name, (int)value[i], var->min, var->max);
            CHECK(fmi2Error);
        }
    }
    v = kc_model_values(inst->model);
    for (i = 0; i < nvr; i++) {
        v->integer[vr[i]] = value[i];
    }
done:
    return finish(inst, status);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    KcInstance *inst = (KcInstance *)c;
    fmi2Status status = fmi2OK;
    KcValues *v;
    const KcBooleanVar *var;
    size_t i;
    if (!inst) {
        return fmi2Error;
    }
    CHECK(check_phase(inst, PHASES_SET, "fmi2SetBoolean"));
    CHECK(check_arrays(inst, "fmi2SetBoolean", nvr, vr, value));
    for (i = 0; i < nvr; i++) {
        CHECK(check_vr(inst, "fmi2SetBoolean", "Boolean", i, vr[i], KC_N_BOOLEAN));
        var = &kc_boolean_vars[vr[i]];
        CHECK(check_settable(inst, "fmi2SetBoolean", var->name, var->causality, var->variability));
    }
    v = kc_model_values(inst->model);
    for (i = 0; i < nvr; i++) {
        v->boolean[vr[i]] = value[i] ? 1 : 0;
    }
done:
    return finish(inst, status);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    KcInstance *inst = (KcInstance *)c;
    fmi2Status status = fmi2OK;
    KcValues *v;
    const KcStringVar *var;
    size_t i;
    size_t n;
    if (!inst) {
        return fmi2Error;
    }
    CHECK(check_phase(inst, PHASES_SET, "fmi2SetString"));
    CHECK(check_arrays(inst, "fmi2SetString", nvr, vr, value));
    for (i = 0; i < nvr; i++) {
        CHECK(check_vr(inst, "fmi2SetString", "String", i, vr[i], KC_N_STRING));
        var = &kc_string_vars[vr[i]];
        CHECK(check_settable(inst, "fmi2SetString", var->name, var->causality, var->variability));
        if (!value[i]) {
            shim_log(inst, fmi2Error, "fmi2SetString: %s: expected a string, got NULL (value[%lu])", var->name,
                     (unsigned long)i);
            CHECK(fmi2Error);
        }
        n = strlen(value[i]);
        if (n >= KC_STRING_CAPACITY) {
            shim_log(inst, fmi2Error, "fmi2SetString: %s has %lu characters: expected fewer than %d", var->name,
                     (unsigned long)n, KC_STRING_CAPACITY);
            CHECK(fmi2Error);
        }
    }
    v = kc_model_values(inst->model);
    for (i = 0; i < nvr; i++) {
        n = strlen(value[i]);
        memmove(v->string[vr[i]], value[i], n + 1); /* memmove: value may be a pointer from fmi2GetString */
    }
done:
    return finish(inst, status);
}

/* ---------------------------------------------------------------------------------------------- */
/* FMU state                                                                                      */

static fmi2Status check_state(const KcInstance *inst, const char *fn, const KcSavedState *s) {
    if (!s) {
        shim_log(inst, fmi2Error, "%s: expected an FMU state, got NULL", fn);
        return fmi2Error;
    }
    if (s->magic != STATE_MAGIC || s->model_size > s->capacity) {
        shim_log(inst, fmi2Error, "%s: the FMU state was not created by fmi2GetFMUstate of %s (or was freed)", fn,
                 KC_MODEL_IDENTIFIER);
        return fmi2Error;
    }
    return fmi2OK;
}

static unsigned char *state_model(KcSavedState *s) {
    return (unsigned char *)s + STATE_MODEL_OFFSET;
}

/* Variable values of a state to restore, by the rules fmi2Set* applies to them: parameters and inputs
 * finite and within [min, max], booleans 0 or 1, strings NUL-terminated within their capacity. */
static int check_values(const KcValues *v, char *msg, size_t len) {
    size_t i;
    for (i = 0; i < KC_N_REAL; i++) {
        const KcRealVar *var = &kc_real_vars[i];
        int settable = var->causality == KC_CAUSALITY_INPUT || var->causality == KC_CAUSALITY_PARAMETER;
        if (settable && !(isfinite(v->real[i]) && v->real[i] >= var->min && v->real[i] <= var->max)) {
            char range[96];
            format_real_range(range, sizeof range, var);
            snprintf(msg, len, "%s = %g: expected a value in %s", var->name, v->real[i], range);
            return -1;
        }
    }
    for (i = 0; i < KC_N_INTEGER; i++) {
        const KcIntegerVar *var = &kc_integer_vars[i];
        int settable = var->causality == KC_CAUSALITY_INPUT || var->causality == KC_CAUSALITY_PARAMETER;
        if (settable && (v->integer[i] < var->min || v->integer[i] > var->max)) {
            snprintf(msg, len, "%s = %d: expected an integer in [%d, %d]", var->name, v->integer[i], var->min,
                     var->max);
            return -1;
        }
    }
    for (i = 0; i < KC_N_BOOLEAN; i++) {
        if (v->boolean[i] != 0 && v->boolean[i] != 1) {
            snprintf(msg, len, "%s = %d: expected a boolean (0 or 1)", kc_boolean_vars[i].name, v->boolean[i]);
            return -1;
        }
    }
    for (i = 0; i < KC_N_STRING; i++) {
        if (memchr(v->string[i], '\0', KC_STRING_CAPACITY) == NULL) {
            snprintf(msg, len, "%s: expected a string of fewer than %d bytes, got no terminating NUL",
                     kc_string_vars[i].name, KC_STRING_CAPACITY);
            return -1;
        }
    }
    return 0;
}

/* A state about to be restored comes from the host as plain bytes: everything in it that the FMU uses
 * as an index, a count, a switch or a clock is checked first (the model's part by kc_model_check_state,
 * state_check.c), so that a damaged state is refused here instead of crashing a later fmi2DoStep. */
static fmi2Status check_restorable(const KcInstance *inst, const char *fn, KcSavedState *s) {
    char msg[512];
    msg[0] = '\0';
    if (!phase_is_valid((int)s->phase) || (s->stop_time_defined != 0 && s->stop_time_defined != 1)) {
        snprintf(msg, sizeof msg, "phase %d, stop-time flag %d: expected a phase of the FMI state machine and 0 or 1",
                 (int)s->phase, s->stop_time_defined);
    } else if (!isfinite(s->time) || !isfinite(s->start_time) || !isfinite(s->stop_time)) {
        snprintf(msg, sizeof msg, "time %g, start time %g, stop time %g: expected finite numbers", s->time,
                 s->start_time, s->stop_time);
    } else if (s->model_size < kc_model_size(NULL)) {
        snprintf(msg, sizeof msg, "%lu model bytes: expected at least the %lu of a model before initialisation",
                 (unsigned long)s->model_size, (unsigned long)kc_model_size(NULL));
    } else if (s->model_size != kc_model_state_size((const KcModel *)state_model(s))) {
        /* The bytes held must be those the model's own counts say its state has (its arrays, the used factors);
         * the header is inside model_size, so these counts are read inside it. */
        snprintf(msg, sizeof msg, "%lu model bytes: expected %lu, what its own counts make its state",
                 (unsigned long)s->model_size, (unsigned long)kc_model_state_size((const KcModel *)state_model(s)));
    } else if (check_values(kc_model_values((KcModel *)state_model(s)), msg, sizeof msg) == 0
               && kc_model_check_state((const KcModel *)state_model(s), msg, sizeof msg) == 0) {
        return fmi2OK;
    }
    shim_log(inst, fmi2Error, "%s: refused a damaged FMU state: %s", fn, msg);
    return fmi2Error;
}

/* A state with room for `bytes` model bytes (only these are written and read), from the host's allocator
 * (zeroed). */
static KcSavedState *new_state(const KcInstance *inst, size_t bytes) {
    KcSavedState *s = (KcSavedState *)inst->mem.alloc(1, STATE_MODEL_OFFSET + bytes);
    if (s) {
        s->magic = STATE_MAGIC;
        s->capacity = bytes;
    }
    return s;
}

static void free_state(const KcInstance *inst, KcSavedState *s) {
    s->magic = 0;
    inst->mem.release(s);
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    KcInstance *inst = (KcInstance *)c;
    fmi2Status status = fmi2OK;
    KcSavedState *s;
    size_t bytes;
    if (!inst) {
        return fmi2Error;
    }
    CHECK(check_phase(inst, PHASES_ANY & ~(unsigned)PHASE_ERROR, "fmi2GetFMUstate"));
    CHECK(check_pointer(inst, "fmi2GetFMUstate", "FMUstate", FMUstate));
    bytes = kc_model_state_size(inst->model);
    s = (KcSavedState *)*FMUstate;
    if (s) {
        CHECK(check_state(inst, "fmi2GetFMUstate", s)); /* overwrite a state obtained before */
    }
    if (!s || s->capacity < bytes) { /* a state of a smaller model: one with room replaces it */
        KcSavedState *grown = new_state(inst, bytes);
        if (!grown) {
            shim_log(inst, fmi2Error, "fmi2GetFMUstate: out of memory (state of %lu bytes)",
                     (unsigned long)(STATE_MODEL_OFFSET + bytes));
            CHECK(fmi2Error);
        }
        if (s) {
            free_state(inst, s);
        }
        s = grown;
    }
    s->phase = inst->phase;
    s->time = inst->time;
    s->start_time = inst->start_time;
    s->stop_time = inst->stop_time;
    s->stop_time_defined = inst->stop_time_defined;
    s->model_size = bytes;
    memcpy(state_model(s), inst->model, s->model_size);
    kc_model_detach((KcModel *)state_model(s));
    *FMUstate = s;
done:
    return finish(inst, status);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    KcInstance *inst = (KcInstance *)c;
    fmi2Status status = fmi2OK;
    KcSavedState *s = (KcSavedState *)FMUstate;
    size_t need;
    if (!inst) {
        return fmi2Error;
    }
    CHECK(check_state(inst, "fmi2SetFMUstate", s));
    CHECK(check_restorable(inst, "fmi2SetFMUstate", s));
    need = kc_model_size((const KcModel *)state_model(s));
    if (need > inst->capacity) { /* a state of a larger model (another vehicle): a block of its size */
        KcModel *grown = (KcModel *)inst->mem.alloc(1, need);
        if (!grown) {
            shim_log(inst, fmi2Error, "fmi2SetFMUstate: out of memory (a model of %lu bytes)", (unsigned long)need);
            CHECK(fmi2Error);
        }
        inst->mem.release(inst->model);
        inst->model = grown;
        inst->capacity = need;
    }
    memcpy(inst->model, state_model(s), s->model_size);
    kc_model_attach(inst->model);
    inst->phase = s->phase;
    inst->time = s->time;
    inst->start_time = s->start_time;
    inst->stop_time = s->stop_time;
    inst->stop_time_defined = s->stop_time_defined;
done:
    return finish(inst, status);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    KcInstance *inst = (KcInstance *)c;
    fmi2Status status = fmi2OK;
    KcSavedState *s;
    if (!inst) {
        return fmi2Error;
    }
    CHECK(check_pointer(inst, "fmi2FreeFMUstate", "FMUstate", FMUstate));
    s = (KcSavedState *)*FMUstate;
    if (!s) {
        goto done;
    }
    CHECK(check_state(inst, "fmi2FreeFMUstate", s));
    free_state(inst, s);
    *FMUstate = NULL;
done:
    return finish(inst, status);
}

static size_t serialized_size(const KcSavedState *s) {
    return SER_HEADER_LEN + s->model_size;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    KcInstance *inst = (KcInstance *)c;
    fmi2Status status = fmi2OK;
    if (!inst) {
        return fmi2Error;
    }
    CHECK(check_state(inst, "fmi2SerializedFMUstateSize", (const KcSavedState *)FMUstate));
    CHECK(check_pointer(inst, "fmi2SerializedFMUstateSize", "size", size));
    *size = serialized_size((const KcSavedState *)FMUstate);
done:
    return finish(inst, status);
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                 size_t size) {
    KcInstance *inst = (KcInstance *)c;
    fmi2Status status = fmi2OK;
    KcSavedState *s = (KcSavedState *)FMUstate;
    unsigned char *out = (unsigned char *)serializedState;
    uint64_t model_size;
    int32_t phase;
    int32_t stop_defined;
    if (!inst) {
        return fmi2Error;
    }
    CHECK(check_state(inst, "fmi2SerializeFMUstate", s));
    CHECK(check_pointer(inst, "fmi2SerializeFMUstate", "serializedState", serializedState));
    if (size != serialized_size(s)) {
        shim_log(inst, fmi2Error, "fmi2SerializeFMUstate: expected size = %lu (fmi2SerializedFMUstateSize), got %lu",
                 (unsigned long)serialized_size(s), (unsigned long)size);
        CHECK(fmi2Error);
    }
    model_size = (uint64_t)s->model_size;
    phase = (int32_t)s->phase;
    stop_defined = (int32_t)s->stop_time_defined;
    memset(out, 0, SER_HEADER_LEN);
    memcpy(out, SER_MAGIC, SER_MAGIC_LEN);
    memcpy(out + SER_OFF_GUID, KC_MODEL_GUID, strlen(KC_MODEL_GUID));
    memcpy(out + SER_OFF_MODEL_SIZE, &model_size, sizeof model_size);
    memcpy(out + SER_OFF_PHASE, &phase, sizeof phase);
    memcpy(out + SER_OFF_STOP_DEFINED, &stop_defined, sizeof stop_defined);
    memcpy(out + SER_OFF_TIME, &s->time, sizeof s->time);
    memcpy(out + SER_OFF_START_TIME, &s->start_time, sizeof s->start_time);
    memcpy(out + SER_OFF_STOP_TIME, &s->stop_time, sizeof s->stop_time);
    memcpy(out + SER_HEADER_LEN, state_model(s), s->model_size);
done:
    return finish(inst, status);
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    KcInstance *inst = (KcInstance *)c;
    fmi2Status status = fmi2OK;
    const unsigned char *in = (const unsigned char *)serializedState;
    char guid[SER_GUID_LEN + 1];
    uint64_t model_size;
    int32_t phase;
    int32_t stop_defined;
    KcSavedState *s;
    KcSavedState *fresh = NULL; /* read and checked here before it replaces anything */
    if (!inst) {
        return fmi2Error;
    }
    CHECK(check_pointer(inst, "fmi2DeSerializeFMUstate", "serializedState", serializedState));
    CHECK(check_pointer(inst, "fmi2DeSerializeFMUstate", "FMUstate", FMUstate));
    if (size < SER_HEADER_LEN || memcmp(in, SER_MAGIC, SER_MAGIC_LEN) != 0) {
        shim_log(inst, fmi2Error, "fmi2DeSerializeFMUstate: not a serialized %s state: expected the magic '%s' "
                 "and at least %d bytes, got %lu bytes", KC_MODEL_IDENTIFIER, SER_MAGIC, SER_HEADER_LEN,
                 (unsigned long)size);
        CHECK(fmi2Error);
    }
    memcpy(guid, in + SER_OFF_GUID, SER_GUID_LEN);
    guid[SER_GUID_LEN] = '\0';
    if (strcmp(guid, KC_MODEL_GUID) != 0) {
        shim_log(inst, fmi2Error, "fmi2DeSerializeFMUstate: state of another build: expected GUID %s, got %s",
                 KC_MODEL_GUID, guid);
        CHECK(fmi2Error);
    }
    memcpy(&model_size, in + SER_OFF_MODEL_SIZE, sizeof model_size);
    if (model_size < (uint64_t)kc_model_size(NULL) || (uint64_t)size != SER_HEADER_LEN + model_size) {
        shim_log(inst, fmi2Error, "fmi2DeSerializeFMUstate: expected a model of at least %lu bytes after the %d-byte "
                 "header, filling the rest, got %lu in %lu bytes", (unsigned long)kc_model_size(NULL),
                 SER_HEADER_LEN, (unsigned long)model_size, (unsigned long)size);
        CHECK(fmi2Error);
    }
    memcpy(&phase, in + SER_OFF_PHASE, sizeof phase);
    memcpy(&stop_defined, in + SER_OFF_STOP_DEFINED, sizeof stop_defined);
    if (!phase_is_valid((int)phase) || (stop_defined != 0 && stop_defined != 1)) {
        shim_log(inst, fmi2Error, "fmi2DeSerializeFMUstate: corrupt header (phase %d, stop flag %d)", (int)phase,
                 (int)stop_defined);
        CHECK(fmi2Error);
    }
    s = (KcSavedState *)*FMUstate;
    if (s) {
        CHECK(check_state(inst, "fmi2DeSerializeFMUstate", s));
    }
    fresh = new_state(inst, (size_t)model_size);
    if (!fresh) {
        shim_log(inst, fmi2Error, "fmi2DeSerializeFMUstate: out of memory");
        CHECK(fmi2Error);
    }
    fresh->phase = (KcPhase)phase;
    fresh->stop_time_defined = (int)stop_defined;
    memcpy(&fresh->time, in + SER_OFF_TIME, sizeof fresh->time);
    memcpy(&fresh->start_time, in + SER_OFF_START_TIME, sizeof fresh->start_time);
    memcpy(&fresh->stop_time, in + SER_OFF_STOP_TIME, sizeof fresh->stop_time);
    fresh->model_size = (size_t)model_size;
    memcpy(state_model(fresh), in + SER_HEADER_LEN, fresh->model_size);
    CHECK(check_restorable(inst, "fmi2DeSerializeFMUstate", fresh));
    if (s && s->capacity >= fresh->model_size) { /* overwrite the state the host passed in */
        memcpy(state_model(s), state_model(fresh), fresh->model_size);
        s->phase = fresh->phase;
        s->time = fresh->time;
        s->start_time = fresh->start_time;
        s->stop_time = fresh->stop_time;
        s->stop_time_defined = fresh->stop_time_defined;
        s->model_size = fresh->model_size;
    } else { /* new, or too small for it: the fresh one replaces it */
        if (s) {
            free_state(inst, s);
        }
        s = fresh;
        fresh = NULL;
    }
    *FMUstate = s;
done:
    if (fresh) {
        free_state(inst, fresh);
    }
    return finish(inst, status);
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    KcInstance *inst = (KcInstance *)c;
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    if (!inst) {
        return fmi2Error;
    }
    shim_log(inst, fmi2Error, "fmi2GetDirectionalDerivative: not supported (providesDirectionalDerivative=false)");
    return finish(inst, fmi2Error);
}

/* ---------------------------------------------------------------------------------------------- */
/* Co-simulation                                                                                  */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    KcInstance *inst = (KcInstance *)c;
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    if (!inst) {
        return fmi2Error;
    }
    shim_log(inst, fmi2Error, "fmi2SetRealInputDerivatives: not supported (canInterpolateInputs=false)");
    return finish(inst, fmi2Error);
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    KcInstance *inst = (KcInstance *)c;
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    if (!inst) {
        return fmi2Error;
    }
    shim_log(inst, fmi2Error, "fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder=0)");
    return finish(inst, fmi2Error);
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    KcInstance *inst = (KcInstance *)c;
    fmi2Status status = fmi2OK;
    double tolerance;
    double t_end;
    int rc;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!inst) {
        return fmi2Error;
    }
    CHECK(check_phase(inst, PHASES_STEPPING, "fmi2DoStep"));
    if (!isfinite(communicationStepSize) || communicationStepSize <= 0.0) {
        shim_log(inst, fmi2Error, "fmi2DoStep: expected communicationStepSize > 0, got %g", communicationStepSize);
        CHECK(fmi2Error);
    }
    tolerance = 1e-9 * fmax(1.0, fabs(inst->time));
    if (!isfinite(currentCommunicationPoint) || fabs(currentCommunicationPoint - inst->time) > tolerance) {
        shim_log(inst, fmi2Error,
                 "fmi2DoStep: expected currentCommunicationPoint = %.17g (the time the FMU has reached), got "
                 "%.17g (allowed difference %g)",
                 inst->time, currentCommunicationPoint, tolerance);
        CHECK(fmi2Error);
    }
    t_end = currentCommunicationPoint + communicationStepSize;
    if (inst->stop_time_defined && t_end > inst->stop_time + 1e-9 * fmax(1.0, fabs(inst->stop_time))) {
        shim_log(inst, fmi2Error, "fmi2DoStep: a step to t = %.17g passes the stop time %.17g of fmi2SetupExperiment",
                 t_end, inst->stop_time);
        CHECK(fmi2Error);
    }
    rc = kc_model_do_step(inst->model, t_end, &inst->log);
    if (rc == KC_DISCARD) {
        shim_log(inst, fmi2Discard,
                 "fmi2DoStep: the model discarded the step from t = %.17g to %.17g; time stays at %.17g (retry "
                 "with a smaller step or restore an FMU state)",
                 inst->time, t_end, inst->time);
        inst->phase = PHASE_STEP_DISCARDED;
        CHECK(fmi2Discard);
    }
    if (rc != KC_OK && rc != KC_WARNING) {
        shim_log(inst, fmi2Error,
                 "fmi2DoStep: the model failed in the step from t = %.17g to %.17g (model status %d); further "
                 "steps are refused until fmi2Reset or fmi2SetFMUstate",
                 inst->time, t_end, rc);
        CHECK(fmi2Error);
    }
    CHECK(status_of_model(rc));
    inst->time = t_end;
    inst->phase = PHASE_STEP_COMPLETE;
done:
    return finish(inst, status);
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    KcInstance *inst = (KcInstance *)c;
    if (!inst) {
        return fmi2Error;
    }
    shim_log(inst, fmi2Error, "fmi2CancelStep: not supported: fmi2DoStep never returns fmi2Pending");
    return finish(inst, fmi2Error);
}

static const char *status_kind_name(fmi2StatusKind s) {
    switch (s) {
    case fmi2DoStepStatus:
        return "fmi2DoStepStatus";
    case fmi2PendingStatus:
        return "fmi2PendingStatus";
    case fmi2LastSuccessfulTime:
        return "fmi2LastSuccessfulTime";
    case fmi2Terminated:
        return "fmi2Terminated";
    }
    return "unknown";
}

/* Status queries that do not apply (fmi2DoStep is synchronous): fmi2Discard with a message. */
static fmi2Status status_not_available(KcInstance *inst, const char *fn, fmi2StatusKind s) {
    fmi2Status status = fmi2OK;
    CHECK(check_phase(inst, PHASES_STEPPING | PHASE_TERMINATED, fn));
    shim_log(inst, fmi2Discard,
             "%s: %s (%d) is not available: fmi2DoStep is synchronous and never returns fmi2Pending", fn,
             status_kind_name(s), (int)s);
    status = fmi2Discard;
done:
    return finish(inst, status);
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    KcInstance *inst = (KcInstance *)c;
    (void)value;
    if (!inst) {
        return fmi2Error;
    }
    return status_not_available(inst, "fmi2GetStatus", s);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    KcInstance *inst = (KcInstance *)c;
    fmi2Status status = fmi2OK;
    if (!inst) {
        return fmi2Error;
    }
    if (s != fmi2LastSuccessfulTime) {
        return status_not_available(inst, "fmi2GetRealStatus", s);
    }
    CHECK(check_phase(inst, PHASES_STEPPING | PHASE_TERMINATED, "fmi2GetRealStatus"));
    CHECK(check_pointer(inst, "fmi2GetRealStatus", "value", value));
    *value = inst->time;
done:
    return finish(inst, status);
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    KcInstance *inst = (KcInstance *)c;
    (void)value;
    if (!inst) {
        return fmi2Error;
    }
    return status_not_available(inst, "fmi2GetIntegerStatus", s);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    KcInstance *inst = (KcInstance *)c;
    fmi2Status status = fmi2OK;
    if (!inst) {
        return fmi2Error;
    }
    if (s != fmi2Terminated) {
        return status_not_available(inst, "fmi2GetBooleanStatus", s);
    }
    CHECK(check_phase(inst, PHASES_STEPPING | PHASE_TERMINATED, "fmi2GetBooleanStatus"));
    CHECK(check_pointer(inst, "fmi2GetBooleanStatus", "value", value));
    *value = fmi2False; /* the FMU never asks the master to end the simulation */
done:
    return finish(inst, status);
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    KcInstance *inst = (KcInstance *)c;
    (void)value;
    if (!inst) {
        return fmi2Error;
    }
    return status_not_available(inst, "fmi2GetStringStatus", s);
}
