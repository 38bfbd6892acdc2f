/* test_capacity.c -- a model larger than the storage is refused with an error naming the limit, and
 * nothing is written out of bounds (run under AddressSanitizer and UBSan).
 *
 * Built with -DKC_MAX_DOF=L, L the unknowns of the kinematic example vehicle with the table held
 * (the caller reads it from the settle message of a normal build); releasing the table's three DOFs
 * then needs L + 3.
 * 1. Initialisation with the table released: refused (KC_ERROR), the message names KC_MAX_DOF = L.
 * 2. Initialisation with the table held: settles. Then a step that releases the table: refused
 *    (KC_ERROR) with the limit named, and the vehicle, rig, variables and clock left as they were
 *    (byte for byte); the next step with the table held again goes on normally.
 * Prints "capacity: ok" when all hold.
 *
 *   test_capacity RESOURCE_DIR */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model_harness.h"


static void kinematic_example(KcModel *m, int table_mode)
{
    KcValues *v = start_values(m);
    v->boolean[VR_KINEMATIC] = 1;
    v->integer[VR_TABLE_Z_MODE] = v->integer[VR_TABLE_ROLL_MODE] = v->integer[VR_TABLE_PITCH_MODE] = table_mode;
}

int main(int argc, char **argv)
{
    if (argc != 2) return 2;
    char limit[64];
    snprintf(limit, sizeof limit, "KC_MAX_DOF = %d", KC_MAX_DOF);
    KcModel *m = (KcModel *)calloc(1, kc_model_size());
    KcModel *before = (KcModel *)calloc(1, kc_model_size());
    if (!m || !before) return 2;
    KcLog log = {emit, NULL};
    int ok = 1;

    kinematic_example(m, 0);
    int rc = kc_model_initialize(m, 0.0, argv[1], &log);
    printf("released table at initialisation: rc %d: %s\n", rc, last);
    ok &= rc == KC_ERROR && strstr(last, limit) != NULL;

    kinematic_example(m, 1);
    rc = kc_model_initialize(m, 0.0, argv[1], &log);
    printf("held table at initialisation: rc %d: %s\n", rc, last);
    if (rc != KC_OK) return 1;
    ok &= m->veh.sys.ndof == KC_MAX_DOF;
    KcValues *v = kc_model_values(m);
    v->boolean[VR_COORD_SYSTEM_SET] = 1;
    ok &= kc_model_do_step(m, 0.01, &log) == KC_OK;

    memcpy(before, m, kc_model_size());
    v->integer[VR_TABLE_Z_MODE] = v->integer[VR_TABLE_ROLL_MODE] = v->integer[VR_TABLE_PITCH_MODE] = 0;
    rc = kc_model_do_step(m, 0.02, &log);
    printf("table released in a step: rc %d: %s\n", rc, last);
    ok &= rc == KC_ERROR && strstr(last, limit) != NULL;
    /* The vehicle, the rig, the variables (but for the inputs just set) and the clock as they were;
     * only the solver's cached factors and predictor may have been dropped. */
    v->integer[VR_TABLE_Z_MODE] = v->integer[VR_TABLE_ROLL_MODE] = v->integer[VR_TABLE_PITCH_MODE] = 1;
    int same = memcmp(&m->veh, &before->veh, sizeof m->veh) == 0 && memcmp(&m->rig, &before->rig, sizeof m->rig) == 0
               && memcmp(&m->v, &before->v, sizeof m->v) == 0 && m->time == before->time
               && m->last_step == before->last_step;
    printf("model unchanged by the refused step: %s\n", same ? "yes" : "no");
    ok &= same;

    v->real[VR_TABLE_Z] = 0.001;
    rc = kc_model_do_step(m, 0.02, &log);
    printf("next step, table held: rc %d\n", rc);
    ok &= rc == KC_OK;
    printf(ok ? "capacity: ok\n" : "capacity: FAILED\n");
    free(m);
    free(before);
    return ok ? 0 : 1;
}
