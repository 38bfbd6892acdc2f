/* multilink.h -- five-link (multi-link) rear suspension template. */
#ifndef KC_MULTILINK_H
#define KC_MULTILINK_H

#include "kc_vehicle_schema.h"
#include "suspension.h"

/* Builds, per side, an upright located by five links from the body (lower front, lower rear, upper front,
 * upper rear, toe link), each a two-force rod with a bushing at either end (ideal joints on the kinematic
 * car); two links with the same upright point are one A-arm; the coil spring with its stops from the body
 * to the part rear.multilink.spring_on names; the anti-roll bar with drop links; tyres. Not steered.
 * corners[0] left, corners[1] right. */
int kc_multilink_build(KcBuildContext *c, const KcVehicleParams *v, KcCorner corners[2]);

#endif
