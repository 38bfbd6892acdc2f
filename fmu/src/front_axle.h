/* front_axle.h -- the parts every front template shares: the anti-roll bar, the rack with its housing and
 * drive, the tie rods and an A-arm's body pivots (macpherson.c, double_wishbone.c). */
#ifndef KC_FRONT_AXLE_H
#define KC_FRONT_AXLE_H

#include "kc_vehicle_schema.h"
#include "macpherson.h"
#include "suspension.h"

/* Checks of the bar (its arm off the bar axis, the drop link from front.hardpoints.arb_arm_end to
 * droplink_upper of length and turning the bar) and of the front bump and rebound stop lengths. */
int kc_front_arb_check(KcBuildContext *c, const KcVehicleParams *v);

/* Builds the anti-roll bar's halves (half[0] left, half[1] right: each in its body bushing, twisting against
 * the other by the bar's rate) and the rack (its housing on its mounts, column, pinion, assist and travel
 * stops); sets steer's rack, housing, drive and travel_per_rad (its sign from the steering arm's side of the
 * wheel centre). The drop links and tie rods are the corners' (kc_add_tie_rod). */
int kc_front_arb_rack_build(KcBuildContext *c, const KcVehicleParams *v, int half[2], KcSteering *steer);

/* The tie rod of corner `sfx` from ti on the rack to to on the upright: a spring of the vehicle's tie-rod
 * rate, or a distance joint when rigid (or the car kinematic). Returns its element index or -1. */
int kc_add_tie_rod(KcBuildContext *c, const KcVehicleParams *v, const char *sfx, int rack, int up, const double ti[3],
                   const double to[3]);

/* An A-arm's body pivots at front and rear (world, the corner's side): a bushing at each (axis along the
 * pivot axis, front - rear), a ball joint where one is ideal, an ideal revolute about the axis where both
 * are. Names: <arm>_front_bushing<sfx>, <arm>_rear_bushing<sfx> or <arm>_pivots<sfx>. bushing[0], [1]: the
 * front and rear bushing elements, -1 where ideal. Returns 0 or -1. */
int kc_add_a_arm_pivots(KcBuildContext *c, const char *arm_name, const char *sfx, int arm, const double front[3],
                        const double rear[3], const KcBushingSpec *front_spec, const KcBushingSpec *rear_spec,
                        int bushing[2]);

/* The corner's coil spring `name` from `top` on body bi to `low` on body bj, with the front bump and
 * rebound stops on its line; a compliant mount of axial rate k_mount (0: rigid) in series with the coil.
 * Returns its element index or -1. */
int kc_add_front_spring(KcBuildContext *c, const KcVehicleParams *v, const char *name, int bi, int bj,
                        const double top[3], const double low[3], double k_mount);

/* The corner's wheel on the upright `up` (centre wc, the corner's side): its axle from the front toe and
 * camber, the stand-still tyre and its hub clamp (corner->axle_local, ->tyre, ->hub). Returns 0 or -1. */
int kc_add_front_wheel(KcBuildContext *c, const KcVehicleParams *v, const char *sfx, int up, const double wc[3],
                       int side, KcCorner *corner);

#endif
