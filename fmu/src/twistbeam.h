/* twistbeam.h -- twist-beam rear axle. */
#ifndef KC_TWISTBEAM_H
#define KC_TWISTBEAM_H

#include "kc_vehicle_schema.h"
#include "suspension.h"

/* Builds two trailing arms, each pivoting on the body about the axle's pivot axis (the line
 * through the left pivot and its mirror image), joined by the beam as a torsion spring about
 * that axis, so that the wheels are coupled in roll and free in parallel travel; coil springs
 * with bump and rebound stops between arm and body; tyres. corners[0] left, corners[1] right. */
int kc_twistbeam_build(KcBuildContext *c, const KcVehicleParams *v, KcCorner corners[2]);

#endif
