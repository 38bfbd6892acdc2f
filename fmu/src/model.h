/* model.h -- the kcrig model instance: one block, this header and then its arrays (model_storage.h), plain
 * data but for pointers into the block that kc_model_attach re-fixes, so that an FMU state is a copy. */
#ifndef KC_MODEL_H
#define KC_MODEL_H

#include <stddef.h>

#include "kc_vehicle_schema.h"
#include "model_api.h"
#include "model_storage.h"
#include "rig.h"
#include "solver.h"
#include "vehicle_model.h"

struct KcModel {
    KcValues v;               /* first member: every FMI variable */
    KcVehicleParams params;   /* the vehicle file, in SI */
    KcVehicleModel veh;
    KcRig rig;
    double time;
    double last_step;         /* size of the previous solver step (predictor scaling) */
    double prev_real[KC_N_REAL]; /* Real inputs at the last communication point (the entries of
                                  * kc_real_inputs; the others are not kept): where the inputs of a
                                  * step split for the table controller start */
    double last_input_step[KC_N_REAL_INPUTS]; /* change of each Real input (entry q: kc_real_inputs[q]) over
                                               * the previous solver step: the predictor extrapolates only a
                                               * smooth change */
    int initialized;
    KcStorageRoom room;       /* what the block's arrays after this header are sized for (zero: none yet) */
    KcSolver solver;
    KcSolverWork work;        /* scratch of a solve, not state: never saved, restored or reset */
};

/* Where the arrays start: the header rounded up to a cache line (model_storage.h gives their layout). */
#define KC_MODEL_HEADER ((sizeof(KcModel) + 63u) & ~(size_t)63u)

#endif
