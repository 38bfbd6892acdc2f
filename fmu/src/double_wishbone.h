/* double_wishbone.h -- double wishbone front: upper and lower A-arms, steered through a tie rod. */
#ifndef KC_DOUBLE_WISHBONE_H
#define KC_DOUBLE_WISHBONE_H

#include "kc_vehicle_schema.h"
#include "macpherson.h"
#include "suspension.h"

/* Builds the front axle (front.template = DoubleWishbone): per side a lower and an upper A-arm, each on its
 * two body pivots (front.hardpoints.lca_front/lca_rear, uca_front/uca_rear: a bushing at each, with its axis
 * along the pivot axis, or the ideal revolute) and a ball joint on the upright (lca_outer, uca_outer); the
 * upright with the wheel centre and the steering arm, whose tie rod runs to the rack; a coilover (spring and
 * damper on one line, spring_upper on the body to spring_lower on the arm front.coilover_arm names) carrying
 * the bump and rebound stops on its line, its end mounts' axial rate in series with the spring; the tyre;
 * the anti-roll bar's drop link from the bar arm to the lower arm (droplink_upper). The bar and the rack are
 * the MacPherson's (front_axle.h). Each corner's steering axis is the line through its two ball joints
 * (KcCorner.axis_upper). corners[0] left, corners[1] right. */
int kc_double_wishbone_build(KcBuildContext *c, const KcVehicleParams *v, KcCorner corners[2], KcSteering *steer);

#endif
