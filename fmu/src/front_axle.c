/* front_axle.c -- the parts the front templates share (see front_axle.h). */
#include "front_axle.h"

#include <math.h>
#include <stdio.h>

#include "linalg.h"

#define HP(name) v->front_hardpoints_##name
#define KEY(name) "front.hardpoints." #name
#define BU(which, rate) v->front_bushings_##which##_##rate

int kc_front_arb_check(KcBuildContext *c, const KcVehicleParams *v)
{
    if (kc_check_anti_roll_bar(c, v->front_anti_roll_bar_torsional_rate, HP(arb_pivot), HP(arb_arm_end),
                               HP(droplink_upper), KEY(arb_pivot), KEY(arb_arm_end), KEY(droplink_upper)))
        return -1;
    if (kc_check_stop_lengths(c, "front", v->front_bump_stop_length, v->front_rebound_stop_length)) return -1;
    return 0;
}

int kc_front_arb_rack_build(KcBuildContext *c, const KcVehicleParams *v, int half[2], KcSteering *steer)
{
    /* Steering left turns the front of the left wheel to +y. With the steering arm behind the
     * wheel centre the rack must then move to -y, in front of it to +y. */
    double arm_dir = (HP(tierod_outer)[0] < HP(wheel_center)[0]) ? -1.0 : 1.0;
    steer->travel_per_rad = arm_dir * v->front_steering_rack_travel_per_rev / (2.0 * KC_PI);

    /* Anti-roll bar halves: each pivots on the body about the bar axis (a line parallel to y
     * through arb_pivot and its mirror image), through its body bushing and the bar centre. */
    double yaxis[3] = {0.0, 1.0, 0.0};
    KcBushingSpec arb_spec = KC_BUSHING_SPEC(v->front_bushings_arb, "front.bushings.arb");
    int arb_compliant = kc_is_compliant(c, &arb_spec);
    for (int k = 0; k < 2; k++) {
        int side = k == 0 ? 1 : -1;
        char nm[KC_NAME_LEN];
        double piv[3];
        kc_mirror(piv, HP(arb_pivot), side);
        snprintf(nm, sizeof nm, "arb_half%s", side > 0 ? "_FL" : "_FR");
        half[k] = kc_add_body(c, nm, piv);
        if (half[k] < 0) return -1;
        snprintf(nm, sizeof nm, "arb_bushing%s", side > 0 ? "_FL" : "_FR");
        int idx = arb_compliant ? kc_add_bushing(c, nm, c->chassis, half[k], piv, yaxis, &arb_spec)
                                : kc_add_revolute(c, nm, c->chassis, half[k], piv, yaxis);
        if (idx < 0) return -1;
    }
    if (kc_add_torsion(c, "anti_roll_bar_F", half[0], half[1], yaxis,
                       v->front_anti_roll_bar_torsional_rate) < 0) return -1;
    /* The bar is one piece: stiff in bending, it carries the drop links' moments about x and z from
     * one bushing to the other (a couple of radial bushing forces) and twists only about its axis. A
     * revolute at the bar centre joins the halves (the twist stays the torsion spring's). On ideal
     * bushings each half's revolute to the body already does this; a third would be redundant. */
    if (arb_compliant) {
        double centre[3] = {HP(arb_pivot)[0], 0.0, HP(arb_pivot)[2]};
        if (kc_add_revolute(c, "anti_roll_bar_F_centre", half[0], half[1], centre, yaxis) < 0) return -1;
    }

    /* Rack: slides in its housing on the body, driven by the column, pinion and assist. */
    double rack_ref[3] = {HP(tierod_inner)[0], 0.0, HP(tierod_inner)[2]};
    int rack = kc_add_body(c, "rack", rack_ref);
    if (rack < 0) return -1;
    steer->rack = rack;
    /* The housing on its mounts: a bushing free along the rack axis (the slide is the drive's), or
     * an ideal prismatic joint. The housing's own axial give is lumped into the column. */
    KcBushingSpec mounts = {{0.0, BU(rack_mounts, radial), BU(rack_mounts, torsional), BU(rack_mounts, conical)},
                            {NULL, &BU(rack_mounts, radial_curve), &BU(rack_mounts, torsional_curve),
                             &BU(rack_mounts, conical_curve)},
                            0.0, {0.0, 0.0}, {0.0, 0.0}, "front.bushings.rack_mounts"};
    if (kc_is_compliant(c, &mounts))
        steer->housing = kc_add_bushing(c, "rack_mounts", c->chassis, rack, rack_ref, yaxis, &mounts);
    else
        steer->housing = kc_add_prismatic(c, "rack_housing", c->chassis, rack, rack_ref, yaxis);
    KcRackDriveSpec drive = {v->front_steering_column_rate, steer->travel_per_rad, v->front_steering_assist_force,
                             v->front_steering_assist_torque, v->front_steering_assist_max_force,
                             {v->front_steering_rack_stop_travel, v->front_steering_rack_stop_rate,
                              v->front_steering_rack_stop_progression}};
    steer->drive = kc_add_rack_drive(c, "steering_column", c->chassis, rack, rack_ref, yaxis, &drive);
    if (steer->housing < 0 || steer->drive < 0) return -1;
    /* A disconnected bar on ideal bushings would turn freely: a token rate to the body keeps its halves
     * parked (compliant bushings have a torsional rate of their own). */
    if (!arb_compliant)
        for (int k = 0; k < 2; k++)
            if (kc_add_torsion(c, k == 0 ? "arb_park_FL" : "arb_park_FR", c->chassis, half[k], yaxis, 1.0) < 0)
                return -1;
    return 0;
}

int kc_add_tie_rod(KcBuildContext *c, const KcVehicleParams *v, const char *sfx, int rack, int up, const double ti[3],
                   const double to[3])
{
    char nm[KC_NAME_LEN];
    snprintf(nm, sizeof nm, "tie_rod%s", sfx);
    if (kc_is_compliant_rate(c, v->front_steering_tie_rod_rate))
        return kc_add_spring(c, nm, rack, up, ti, to, v->front_steering_tie_rod_rate, v3_dist(ti, to), NULL, NULL);
    return kc_add_distance(c, nm, rack, up, ti, to);
}

int kc_add_a_arm_pivots(KcBuildContext *c, const char *arm_name, const char *sfx, int arm, const double front[3],
                        const double rear[3], const KcBushingSpec *front_spec, const KcBushingSpec *rear_spec,
                        int bushing[2])
{
    char nm[KC_NAME_LEN];
    double axis[3];
    v3_sub(axis, front, rear);
    int bf = kc_is_compliant(c, front_spec), br = kc_is_compliant(c, rear_spec), ok = 0;
    bushing[0] = bushing[1] = -1;
    if (!bf && !br) {
        snprintf(nm, sizeof nm, "%s_pivots%s", arm_name, sfx);
        return kc_add_revolute(c, nm, c->chassis, arm, front, axis) < 0 ? -1 : 0;
    }
    snprintf(nm, sizeof nm, "%s_front_bushing%s", arm_name, sfx);
    int idx = bf ? kc_add_bushing(c, nm, c->chassis, arm, front, axis, front_spec) : kc_add_ball(c, nm, c->chassis, arm, front);
    ok |= idx < 0;
    if (bf) bushing[0] = idx;
    snprintf(nm, sizeof nm, "%s_rear_bushing%s", arm_name, sfx);
    idx = br ? kc_add_bushing(c, nm, c->chassis, arm, rear, axis, rear_spec) : kc_add_ball(c, nm, c->chassis, arm, rear);
    ok |= idx < 0;
    if (br) bushing[1] = idx;
    return ok ? -1 : 0;
}

int kc_add_front_spring(KcBuildContext *c, const KcVehicleParams *v, const char *name, int bi, int bj,
                        const double top[3], const double low[3], double k_mount)
{
    KcStop bump = {v->front_bump_stop_length, v->front_bump_stop_rate, v->front_bump_stop_progression};
    KcStop rebound = {v->front_rebound_stop_length, v->front_rebound_stop_rate, v->front_rebound_stop_progression};
    double k_spring = v->front_spring_rate;
    if (kc_is_compliant_rate(c, k_mount)) k_spring = k_spring * k_mount / (k_spring + k_mount);
    return kc_add_spring(c, name, bi, bj, top, low, k_spring, v->front_spring_free_length, &bump, &rebound);
}

int kc_add_front_wheel(KcBuildContext *c, const KcVehicleParams *v, const char *sfx, int up, const double wc[3],
                       int side, KcCorner *corner)
{
    double rates[6] = {v->front_tyre_longitudinal_rate, v->front_tyre_lateral_rate, v->front_tyre_vertical_rate,
                       v->front_tyre_lean_rate, 0.0, v->front_tyre_yaw_rate};
    return kc_add_wheel(c, sfx, up, wc, side, v->front_wheel_toe, v->front_wheel_camber, v->front_tyre_unloaded_radius,
                        rates, corner);
}
