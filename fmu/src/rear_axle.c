/* rear_axle.c -- the parts the rear templates share (see rear_axle.h). */
#include "rear_axle.h"

#include <stdio.h>

int kc_add_rear_spring(KcBuildContext *c, const KcVehicleParams *v, const char *name, int bi, int bj,
                       const double top[3], const double low[3])
{
    KcStop bump = {v->rear_bump_stop_length, v->rear_bump_stop_rate, v->rear_bump_stop_progression};
    KcStop rebound = {v->rear_rebound_stop_length, v->rear_rebound_stop_rate, v->rear_rebound_stop_progression};
    return kc_add_spring(c, name, bi, bj, top, low, v->rear_spring_rate, v->rear_spring_free_length, &bump, &rebound);
}

int kc_add_rear_wheel(KcBuildContext *c, const KcVehicleParams *v, const char *sfx, int carrier, const double wc[3],
                      int side, KcCorner *corner)
{
    char nm[KC_NAME_LEN];
    kc_axle_from_toe_camber(corner->axle_local, v->rear_wheel_toe, v->rear_wheel_camber, side);
    snprintf(nm, sizeof nm, "tyre%s", sfx);
    double rates[6] = {v->rear_tyre_longitudinal_rate, v->rear_tyre_lateral_rate, v->rear_tyre_vertical_rate,
                       v->rear_tyre_lean_rate, 0.0, v->rear_tyre_yaw_rate};
    corner->tyre = kc_add_tyre(c, nm, carrier, side, wc, corner->axle_local, v->rear_tyre_unloaded_radius, rates);
    corner->hub = corner->tyre + 1;
    return corner->tyre < 0 ? -1 : 0;
}
