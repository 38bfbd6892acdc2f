/* geometry_outputs.h -- the pose.* outputs: where every rigid body of the vehicle is, for a picture of the
 * car on the rig (kcengine.view). Computed only when the parameter geometry_outputs is on. */
#ifndef KC_GEOMETRY_OUTPUTS_H
#define KC_GEOMETRY_OUTPUTS_H

#include "model_api.h"
#include "rig.h"
#include "vehicle_model.h"

/* Writes the pose.* outputs from the current (converged) state: the vehicle axes in ground axes, and for
 * each rigid body the motion from the vehicle file's design frame to vehicle axes (x_v = R x_design + t:
 * t and the rotation vector of R). A body the model does not have reads 0. */
void kc_geometry_outputs(const KcRig *rig, const KcVehicleModel *vm, KcValues *v);

#endif
