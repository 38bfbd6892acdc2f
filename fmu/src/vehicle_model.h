/* vehicle_model.h -- the full vehicle on the rig: body on the table, front and rear axles. */
#ifndef KC_VEHICLE_MODEL_H
#define KC_VEHICLE_MODEL_H

#include <stddef.h>

#include "kc_vehicle_schema.h"
#include "macpherson.h"
#include "suspension.h"
#include "system.h"

#define KC_GRAVITY 9.80665

enum { KC_FL = 0, KC_FR = 1, KC_RL = 2, KC_RR = 3, KC_NCORNER = 4 };

typedef struct KcVehicleModel {
    KcSystem sys;
    int chassis;               /* table body; local axes = design axes about the rig centre */
    KcCorner corner[KC_NCORNER];
    KcSteering steering;
    double total_mass;         /* kg */
    double sprung_mass;        /* kg */
    double sprung_cog[3];      /* design frame (m) */
} KcVehicleModel;

/* Builds the vehicle from validated parameters; checks the geometry and the mass split. The system's
 * tables grow from `mem` (vm->sys.grow); the caller moves them into the model's storage. Returns 0, or -1
 * with a message naming the vehicle-file keys involved (then nothing is left allocated). */
int kc_vehicle_build(KcVehicleModel *vm, const KcVehicleParams *p, int kinematic, const KcMemory *mem, char *err,
                     size_t errlen);

/* At an accepted communication point: whether the rack has come onto one of its travel stops since the
 * last one (once per contact; leaving the stop re-arms it). Returns 1 with a message for the log, else 0. */
int kc_vehicle_stop_news(KcVehicleModel *vm, char *msg, size_t len);


#endif
