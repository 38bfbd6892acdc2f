/* rear_axle.h -- the parts the rear templates share: the coil spring with the rear stops, the wheel. */
#ifndef KC_REAR_AXLE_H
#define KC_REAR_AXLE_H

#include "kc_vehicle_schema.h"
#include "suspension.h"

/* The corner's coil spring `name` from `top` on body bi to `low` on body bj, of the rear spring's rate and
 * free length, with the rear bump and rebound stops on its line. Returns its element index or -1. */
int kc_add_rear_spring(KcBuildContext *c, const KcVehicleParams *v, const char *name, int bi, int bj,
                       const double top[3], const double low[3]);

/* The corner's wheel on the carrier `carrier` (centre wc, the corner's side): its axle from the rear toe and
 * camber, the stand-still tyre and its hub clamp (corner->axle_local, ->tyre, ->hub). Returns 0 or -1. */
int kc_add_rear_wheel(KcBuildContext *c, const KcVehicleParams *v, const char *sfx, int carrier, const double wc[3],
                      int side, KcCorner *corner);

/* The rear anti-roll bar: a half per side pivoting on the body about the bar axis (parallel to y through
 * `pivot`, the left side's; mirrored for the right) in its body bushing `mount` (an ideal revolute where
 * kc_is_compliant says so), the torsion spring `rate` (N.m/rad) between the halves, and a drop link (distance
 * joint) from each arm end `arm_end` to `drop_lower` on body `to[k]` (k = 0 left, 1 right). On compliant
 * bushings a revolute at the bar's centre keeps it one piece, stiff in bending (as front_axle.c's bar); on
 * ideal ones each half's revolute already does. Returns 0 or -1. */
int kc_add_rear_anti_roll_bar(KcBuildContext *c, const double pivot[3], const double arm_end[3],
                              const double drop_lower[3], const int to[2], const KcBushingSpec *mount, double rate);

#endif
