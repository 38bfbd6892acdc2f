/* model.h -- the kcrig model instance: plain data only, so an FMU state is a copy. */
#ifndef KC_MODEL_H
#define KC_MODEL_H

#include "kc_vehicle_schema.h"
#include "model_api.h"
#include "rig.h"
#include "solver.h"
#include "vehicle_model.h"

struct KcModel {
    KcValues v;               /* first member: every FMI variable */
    KcVehicleParams params;   /* the vehicle file, in SI */
    KcVehicleModel veh;
    KcSolver solver;
    KcRig rig;
    double time;
    double last_step;         /* size of the previous communication step (predictor scaling) */
    int initialized;
};

#endif
