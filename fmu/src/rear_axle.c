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
    double rates[6] = {v->rear_tyre_longitudinal_rate, v->rear_tyre_lateral_rate, v->rear_tyre_vertical_rate,
                       v->rear_tyre_lean_rate, 0.0, v->rear_tyre_yaw_rate};
    return kc_add_wheel(c, sfx, carrier, wc, side, v->rear_wheel_toe, v->rear_wheel_camber, v->rear_tyre_unloaded_radius,
                        rates, corner);
}

int kc_add_rear_anti_roll_bar(KcBuildContext *c, const double pivot[3], const double arm_end[3],
                              const double drop_lower[3], const int to[2], const KcBushingSpec *mount, double rate)
{
    double yaxis[3] = {0.0, 1.0, 0.0};
    int compliant = kc_is_compliant(c, mount), half[2];
    for (int k = 0; k < 2; k++) {
        int side = k == 0 ? 1 : -1;
        const char *sfx = side > 0 ? "_RL" : "_RR";
        char nm[KC_NAME_LEN];
        double piv[3], ae[3], dl[3];
        kc_mirror(piv, pivot, side);
        kc_mirror(ae, arm_end, side);
        kc_mirror(dl, drop_lower, side);
        snprintf(nm, sizeof nm, "arb_half%s", sfx);
        half[k] = kc_add_body(c, nm, piv);
        if (half[k] < 0) return -1;
        snprintf(nm, sizeof nm, "arb_bushing%s", sfx);
        int idx = compliant ? kc_add_bushing(c, nm, c->chassis, half[k], piv, yaxis, mount)
                            : kc_add_revolute(c, nm, c->chassis, half[k], piv, yaxis);
        snprintf(nm, sizeof nm, "drop_link%s", sfx);
        if (idx < 0 || kc_add_distance(c, nm, half[k], to[k], ae, dl) < 0) return -1;
    }
    if (kc_add_torsion(c, "anti_roll_bar_R", half[0], half[1], yaxis, rate) < 0) return -1;
    if (compliant) {
        double centre[3] = {pivot[0], 0.0, pivot[2]};
        if (kc_add_revolute(c, "anti_roll_bar_R_centre", half[0], half[1], centre, yaxis) < 0) return -1;
    }
    return 0;
}
