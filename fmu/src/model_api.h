/*
 * model_api.h -- the contract between the FMI 2.0 shim (fmi2_shim.c) and a model.
 *
 * The model never sees FMI types. The shim owns the instance, the call-sequence
 * state machine, the logger and every fmi2* entry point; the model implements
 * the kc_model_* hooks below. All model state lives in one block of memory
 * (KcModel, defined by the model's model.h, and whatever arrays follow it), so
 * saving and restoring the FMU state is one memcpy of a size the model gives;
 * pointers inside the block are re-fixed by kc_model_attach after a copy.
 */
#ifndef KC_MODEL_API_H
#define KC_MODEL_API_H

#include <stddef.h>
#include "kc_memory.h"
#include "kc_variables.h" /* generated from fmu/variables.csv */

#define KC_STRING_CAPACITY 4096

/* Return codes of model hooks (KINSOL style): 0 ok, > 0 recoverable, < 0 fatal. */
#define KC_OK 0
#define KC_WARNING 1 /* result usable, something worth a log line */
#define KC_DISCARD 2 /* step not taken (e.g. no convergence); state unchanged, retry possible */
#define KC_ERROR (-1)

/* Every variable value of the FMU, indexed by value reference (per type). */
typedef struct KcValues {
    double real[KC_N_REAL];
    int integer[KC_N_INTEGER];
    int boolean[KC_N_BOOLEAN];
    char string[KC_N_STRING][KC_STRING_CAPACITY];
} KcValues;

/* Logger handed to the model: emit(ctx, status, message) with status one of KC_OK..KC_ERROR. */
typedef struct KcLog {
    void (*emit)(void *ctx, int status, const char *message);
    void *ctx;
} KcLog;

/* printf-style helper implemented by the shim; never fails, truncates long messages. */
void kc_log(const KcLog *log, int status, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* Converts an FMI resource location or a file path to a plain path.
 * Accepts "file:///C:/x%20y", "file:/home/x", "file://localhost/home/x" and plain paths;
 * percent-decodes. Returns 0 on success, -1 if it does not fit in outlen or is not a file URI/path. */
int kc_uri_to_path(const char *uri, char *out, size_t outlen);

typedef struct KcModel KcModel; /* plain data; first member is `KcValues v` */

/* Bytes of m's block: what it was sized for (m null, or a model not yet initialised: the size the shim
 * allocates at instantiation, at least sizeof(KcValues)). A damaged m's counts give 0. */
size_t kc_model_size(const KcModel *m);

/* Bytes at the start of m that are its state: what fmi2GetFMUstate saves, fmi2SetFMUstate restores and
 * fmi2Reset zeroes (the rest is scratch, never read before it is written). At least kc_model_size(NULL),
 * at most kc_model_size(m); depends on m (its counts, the used part of a table); 0 for a damaged m whose
 * counts give no layout. */
size_t kc_model_state_size(const KcModel *m);

/* After a copy of a state into m (a block of at least kc_model_size(m) bytes): re-fixes the pointers
 * inside m from its counts. */
void kc_model_attach(KcModel *m);
/* In a copy that is only kept (an FMU state): nulls those pointers, so that a state's bytes do not depend
 * on where its instance lives. */
void kc_model_detach(KcModel *copy);

/* Called after the shim has written start values into m->v and zeroed the rest of its state
 * (kc_model_state_size bytes; at instantiation all of m). */
void kc_model_reset(KcModel *m);

/* Values of the variables, for the shim's get/set. */
KcValues *kc_model_values(KcModel *m);

/* fmi2ExitInitializationMode: load the vehicle (parameters in (*m)->v, resource_dir is a plain path
 * of the FMU's resources folder or "" when unknown) and solve the initial equilibrium at t_start. The
 * storage is sized from the assembled vehicle: *m is replaced by a block of kc_model_size(*m) bytes from
 * mem (the old one released to mem). Out of memory is KC_ERROR with a message. */
int kc_model_initialize(KcModel **m, double t_start, const char *resource_dir, const KcLog *log, const KcMemory *mem);

/* fmi2SetFMUstate, fmi2DeSerializeFMUstate: checks a model state about to be restored (plain bytes from
 * the host) beyond its variable values, which the shim checks: every index, count and switch within
 * the range of what it refers to. Returns 0, or -1 with a one-line message naming the field in msg. */
int kc_model_check_state(const KcModel *m, char *msg, size_t len);

/* fmi2DoStep: inputs in m->v hold the values for time t_end; compute the state at t_end
 * and write every output into m->v. On KC_DISCARD (no equilibrium found: the importer may retry
 * from the same time with a smaller step) or KC_ERROR (bad input) the model leaves m as it was, but
 * for the solver's cached factors and predictor, which it drops. */
int kc_model_do_step(KcModel *m, double t_end, const KcLog *log);

#endif
