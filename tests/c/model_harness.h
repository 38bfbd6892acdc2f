/* model_harness.h -- what the model-level C tests share: a logger that keeps the last message, and a
 * model with every variable at its start value (as the shim sets them before initialisation). */
#ifndef KC_TEST_MODEL_HARNESS_H
#define KC_TEST_MODEL_HARNESS_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "kc_variables.h"
#include "model.h"

static char last[1024]; /* the model's last log message */

static void emit(void *ctx, int status, const char *message)
{
    (void)ctx;
    (void)status;
    snprintf(last, sizeof last, "%s", message);
}

/* The allocator the models of these tests come from (the shim's is the host's allocateMemory / freeMemory). */
static const KcMemory test_memory = {calloc, free};

/* A model as the shim instantiates it: a block of kc_model_size(NULL) bytes (kc_model_initialize replaces it by one
 * sized from the vehicle; free it with free). */
static KcModel *new_model(void)
{
    return (KcModel *)calloc(1, kc_model_size(NULL));
}

/* Zeroes m's header (what a model before initialisation holds) and sets every variable to its start value;
 * returns its values. */
static KcValues *start_values(KcModel *m)
{
    memset(m, 0, kc_model_size(NULL));
    kc_model_reset(m);
    KcValues *v = kc_model_values(m);
    for (int i = 0; i < KC_N_REAL; i++) v->real[i] = kc_real_vars[i].has_start ? kc_real_vars[i].start : 0.0;
    for (int i = 0; i < KC_N_INTEGER; i++) v->integer[i] = kc_integer_vars[i].has_start ? kc_integer_vars[i].start : 0;
    for (int i = 0; i < KC_N_BOOLEAN; i++) v->boolean[i] = kc_boolean_vars[i].has_start ? kc_boolean_vars[i].start : 0;
    return v;
}

#endif
