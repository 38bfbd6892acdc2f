/* twistbeam.c -- twist-beam rear axle template. */
#include "twistbeam.h"

#include <stdio.h>

#include "linalg.h"

#define HP(name) v->rear_hardpoints_##name
#define KEY(name) "rear.hardpoints." #name
#define BU(rate) v->rear_bushings_pivot_##rate

static int check_geometry(KcBuildContext *c, const KcVehicleParams *v)
{
    const double *left[] = {HP(pivot), HP(wheel_center), HP(spring_upper), HP(spring_lower)};
    const char *keys[] = {KEY(pivot), KEY(wheel_center), KEY(spring_upper), KEY(spring_lower)};
    for (size_t i = 0; i < sizeof(left) / sizeof(left[0]); i++)
        if (kc_check_left(c, left[i], keys[i])) return -1;
    if (kc_check_distinct(c, HP(pivot), KEY(pivot), HP(wheel_center), KEY(wheel_center), 0.05,
                          "the trailing arm")) return -1;
    if (kc_check_distinct(c, HP(spring_upper), KEY(spring_upper), HP(spring_lower), KEY(spring_lower), 0.01,
                          "the coil spring")) return -1;
    if (v->rear_bump_stop_length >= v->rear_rebound_stop_length) {
        snprintf(c->err, c->errlen, "keys 'rear.bump_stop.length_mm' (%.1f) and 'rear.rebound_stop.length_mm' "
                 "(%.1f): expected the bump stop length below the rebound stop length",
                 v->rear_bump_stop_length * 1e3, v->rear_rebound_stop_length * 1e3);
        return -1;
    }
    return 0;
}

int kc_twistbeam_build(KcBuildContext *c, const KcVehicleParams *v, KcCorner corners[2])
{
    if (check_geometry(c, v)) return -1;
    int arm[2];
    for (int k = 0; k < 2; k++) {
        int side = k == 0 ? 1 : -1;
        const char *sfx = side > 0 ? "_RL" : "_RR";
        KcCorner *corner = &corners[k];
        char nm[KC_NAME_LEN];
        double pv[3], wc[3], su[3], sl[3];
        kc_mirror(pv, HP(pivot), side);
        kc_mirror(wc, HP(wheel_center), side);
        kc_mirror(su, HP(spring_upper), side);
        kc_mirror(sl, HP(spring_lower), side);
        snprintf(nm, sizeof nm, "trailing_arm%s", sfx);
        arm[k] = kc_add_body(c, nm, wc);
        if (arm[k] < 0) return -1;
        int bad = 0;
        double yaxis[3] = {0.0, 1.0, 0.0};
        snprintf(nm, sizeof nm, "arm_pivot%s", sfx);
        KcBushingSpec spec = KC_BUSHING_SPEC(v->rear_bushings_pivot, "rear.bushings.pivot");
        corner->bushing[0] = corner->bushing[1] = -1;
        if (kc_is_compliant(c, &spec)) {
            corner->bushing[0] = kc_add_bushing(c, nm, c->chassis, arm[k], pv, yaxis, &spec);
            bad |= corner->bushing[0] < 0;
        } else {
            bad |= kc_add_revolute(c, nm, c->chassis, arm[k], pv, yaxis) < 0;
        }
        snprintf(nm, sizeof nm, "coil_spring%s", sfx);
        KcStop bump = {v->rear_bump_stop_length, v->rear_bump_stop_rate, v->rear_bump_stop_progression};
        KcStop rebound = {v->rear_rebound_stop_length, v->rear_rebound_stop_rate, v->rear_rebound_stop_progression};
        corner->spring = kc_add_spring(c, nm, c->chassis, arm[k], su, sl, v->rear_spring_rate, v->rear_spring_free_length,
                                       &bump, &rebound);
        kc_axle_from_toe_camber(corner->axle_local, v->rear_wheel_toe, v->rear_wheel_camber, side);
        snprintf(nm, sizeof nm, "tyre%s", sfx);
        double rates[6] = {v->rear_tyre_longitudinal_rate, v->rear_tyre_lateral_rate, v->rear_tyre_vertical_rate,
                           v->rear_tyre_lean_rate, 0.0, v->rear_tyre_yaw_rate};
        corner->tyre = kc_add_tyre(c, nm, arm[k], side, wc, corner->axle_local, v->rear_tyre_unloaded_radius, rates);
        corner->hub = corner->tyre + 1;
        snprintf(nm, sizeof nm, "weight_arm%s", sfx);
        bad |= kc_add_weight(c, nm, arm[k], wc, v->rear_unsprung_mass) < 0;
        if (bad || corner->spring < 0 || corner->tyre < 0) return -1;
        corner->side = side;
        corner->carrier = arm[k];
        corner->top_mount = -1; /* a trailing arm has no steering axis */
        v3_copy(corner->wc_design, wc);
    }
    double yaxis[3] = {0.0, 1.0, 0.0};
    if (kc_add_torsion(c, "twist_beam_R", arm[0], arm[1], yaxis, v->rear_twist_beam_torsional_rate) < 0)
        return -1;
    return 0;
}
