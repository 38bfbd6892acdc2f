/* solid_axle.h -- a rigid rear axle on four links (solid_axle.c). */
#ifndef KC_SOLID_AXLE_H
#define KC_SOLID_AXLE_H

#include "kc_vehicle_schema.h"
#include "suspension.h"

/* Builds one axle body carrying both wheels (its reference point midway between the wheel centres, each
 * corner's wc_local the wheel centre on it), located by two lower trailing links and two upper links (rods
 * with a bushing at each end, or distance joints where ideal) and, with rear.solid_axle.lateral Panhard, a
 * Panhard rod, or with Watt, a Watt's linkage (a crank in a revolute on the axle, two rods to the body);
 * coil springs with the rear bump and rebound stops over each wheel; an anti-roll bar in its body bushings
 * with drop links to the axle; tyres. corners[0] left, corners[1] right. 0, or -1 with c->err naming the
 * keys. */
int kc_solid_axle_build(KcBuildContext *c, const KcVehicleParams *v, KcCorner corners[2]);

#endif
