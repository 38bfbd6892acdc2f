/*
 * model.c (empty model) -- implements model_api.h and computes nothing: initialization
 * succeeds, a step writes no output (outputs keep the zeros the shim wrote at reset).
 */
#include "model.h"

size_t kc_model_size(const KcModel *m) {
    (void)m;
    return sizeof(KcModel);
}

size_t kc_model_state_size(const KcModel *m) {
    (void)m;
    return sizeof(KcModel);
}

void kc_model_attach(KcModel *m) {
    (void)m; /* no pointers */
}

void kc_model_detach(KcModel *copy) {
    (void)copy;
}

void kc_model_reset(KcModel *m) {
    (void)m;
}

KcValues *kc_model_values(KcModel *m) {
    return &m->v;
}

int kc_model_initialize(KcModel **m, double t_start, const char *resource_dir, const KcLog *log,
                        const KcMemory *mem) {
    (void)m;
    (void)mem;
    (void)t_start;
    (void)resource_dir;
    (void)log;
    return KC_OK;
}

int kc_model_do_step(KcModel *m, double t_end, const KcLog *log) {
    (void)m;
    (void)t_end;
    (void)log;
    return KC_OK;
}

int kc_model_check_state(const KcModel *m, char *msg, size_t len) {
    (void)m; /* only variable values, which the shim checks */
    (void)msg;
    (void)len;
    return 0;
}
