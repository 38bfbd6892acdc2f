/* macpherson.c -- MacPherson strut template. */
#include "macpherson.h"

#include <math.h>
#include <stdio.h>

#include "linalg.h"
#include "lower_arm.h"

#define HP(name) v->front_hardpoints_##name
#define KEY(name) "front.hardpoints." #name
#define BU(which, rate) v->front_bushings_##which##_##rate

static int check_geometry(KcBuildContext *c, const KcVehicleParams *v)
{
    int two_link = kc_lower_arm_is_two_link(v);
    const double *left[] = {HP(lca_front), HP(lca_rear), HP(lca_outer), HP(strut_top), HP(strut_lower),
                            HP(spring_lower_seat), HP(tierod_inner), HP(tierod_outer), HP(wheel_center),
                            HP(arb_pivot), HP(arb_arm_end), HP(droplink_upper)};
    const char *keys[] = {KEY(lca_front), KEY(lca_rear), KEY(lca_outer), KEY(strut_top), KEY(strut_lower),
                          KEY(spring_lower_seat), KEY(tierod_inner), KEY(tierod_outer), KEY(wheel_center),
                          KEY(arb_pivot), KEY(arb_arm_end), KEY(droplink_upper)};
    for (size_t i = 0; i < sizeof(left) / sizeof(left[0]); i++)
        if (!(two_link && left[i] == HP(lca_outer)) && kc_check_left(c, left[i], keys[i])) return -1;
    if (kc_check_distinct(c, HP(lca_front), KEY(lca_front), HP(lca_rear), KEY(lca_rear), 0.01,
                          "the lower control arm pivot axis")) return -1;
    if (kc_check_distinct(c, HP(strut_top), KEY(strut_top), HP(strut_lower), KEY(strut_lower), 0.01,
                          "the strut axis")) return -1;
    if (kc_check_distinct(c, HP(tierod_inner), KEY(tierod_inner), HP(tierod_outer), KEY(tierod_outer), 0.01,
                          "the tie rod")) return -1;
    if (kc_check_distinct(c, HP(strut_top), KEY(strut_top), HP(spring_lower_seat), KEY(spring_lower_seat), 0.01,
                          "the coil spring")) return -1;
    if (kc_check_distinct(c, HP(arb_arm_end), KEY(arb_arm_end), HP(droplink_upper), KEY(droplink_upper), 0.001,
                          "the drop link")) return -1;
    if (two_link) {
        if (kc_two_link_check(c, v)) return -1;
    } else {
        /* The ball joint must lie off the pivot axis, or the arm cannot hold the upright. */
        double axis[3], rel[3], perp[3];
        v3_sub(axis, HP(lca_rear), HP(lca_front));
        v3_normalize(axis, axis);
        v3_sub(rel, HP(lca_outer), HP(lca_front));
        v3_cross(perp, axis, rel);
        if (v3_norm(perp) < 0.02) {
            snprintf(c->err, c->errlen,
                     "key '%s': the ball joint is %.1f mm from the lower control arm pivot axis (expected at least "
                     "20 mm): the linkage cannot be assembled", KEY(lca_outer), v3_norm(perp) * 1e3);
            return -1;
        }
    }
    /* The bar arm end must lie off the bar axis (parallel to y). */
    double arm = hypot(HP(arb_arm_end)[0] - HP(arb_pivot)[0], HP(arb_arm_end)[2] - HP(arb_pivot)[2]);
    if (v->front_anti_roll_bar_torsional_rate > 0.0 && arm < 0.01) {
        snprintf(c->err, c->errlen, "key '%s': the anti-roll bar arm is %.1f mm long about the bar axis "
                 "(expected at least 10 mm)", KEY(arb_arm_end), arm * 1e3);
        return -1;
    }
    /* The drop link must be able to turn the bar: its line must pass the bar axis at a distance. */
    double link[3], r[3], ey[3] = {0.0, 1.0, 0.0}, t[3];
    v3_sub(link, HP(droplink_upper), HP(arb_arm_end));
    v3_normalize(link, link);
    v3_sub(r, HP(arb_arm_end), HP(arb_pivot));
    v3_cross(t, ey, r);
    if (fabs(v3_dot(link, t)) < 0.005) {
        snprintf(c->err, c->errlen, "keys '%s', '%s' and '%s': the drop link passes %.1f mm from the anti-roll bar "
                 "axis (expected at least 5 mm): the bar cannot be assembled", KEY(arb_pivot), KEY(arb_arm_end),
                 KEY(droplink_upper), fabs(v3_dot(link, t)) * 1e3);
        return -1;
    }
    if (v->front_bump_stop_length >= v->front_rebound_stop_length) {
        snprintf(c->err, c->errlen, "keys 'front.bump_stop.length_mm' (%.1f) and 'front.rebound_stop.length_mm' "
                 "(%.1f): expected the bump stop length below the rebound stop length",
                 v->front_bump_stop_length * 1e3, v->front_rebound_stop_length * 1e3);
        return -1;
    }
    return 0;
}

static int build_corner(KcBuildContext *c, const KcVehicleParams *v, int side, int arb_half, int rack,
                        KcCorner *corner, int *tie_rod, int *drop_link)
{
    const char *sfx = side > 0 ? "_FL" : "_FR";
    char nm[KC_NAME_LEN];
    double lf[3], lr[3], lo[3], st[3], sl[3], ss[3], ti[3], to[3], wc[3], du[3], ae[3], ref[3];
    kc_mirror(lf, HP(lca_front), side);
    kc_mirror(lr, HP(lca_rear), side);
    kc_mirror(lo, HP(lca_outer), side);
    kc_mirror(st, HP(strut_top), side);
    kc_mirror(sl, HP(strut_lower), side);
    kc_mirror(ss, HP(spring_lower_seat), side);
    kc_mirror(ti, HP(tierod_inner), side);
    kc_mirror(to, HP(tierod_outer), side);
    kc_mirror(wc, HP(wheel_center), side);
    kc_mirror(du, HP(droplink_upper), side);
    kc_mirror(ae, HP(arb_arm_end), side);

    int two_link = kc_lower_arm_is_two_link(v), lca = -1;
    for (int i = 0; i < 3; i++) ref[i] = (lf[i] + lr[i] + lo[i]) / 3.0;
    if (!two_link) {
        snprintf(nm, sizeof nm, "lca%s", sfx);
        if ((lca = kc_add_body(c, nm, ref)) < 0) return -1;
    }
    snprintf(nm, sizeof nm, "upright%s", sfx);
    int up = kc_add_body(c, nm, wc);
    if (up < 0) return -1;

    double strut_dir[3], lca_axis[3];
    v3_sub(strut_dir, st, sl);
    v3_sub(lca_axis, lf, lr);
    int ok = 0;
    /* Lower control arm pivots: bushings, or an ideal revolute (both ideal) or ball (one ideal). */
    KcBushingSpec front_spec = KC_BUSHING_SPEC(v->front_bushings_lca_front, "front.bushings.lca_front");
    KcBushingSpec rear_spec = KC_BUSHING_SPEC(v->front_bushings_lca_rear, "front.bushings.lca_rear");
    int bf = kc_is_compliant(c, &front_spec);
    int br = kc_is_compliant(c, &rear_spec);
    corner->bushing[0] = corner->bushing[1] = -1;
    corner->lower_links = 0;
    if (two_link) {
        ok |= kc_two_link_build(c, v, side, up, corner) < 0;
    } else if (!bf && !br) {
        snprintf(nm, sizeof nm, "lca_pivots%s", sfx); ok |= kc_add_revolute(c, nm, c->chassis, lca, lf, lca_axis) < 0;
    } else {
        snprintf(nm, sizeof nm, "lca_front_bushing%s", sfx);
        int idx = bf ? kc_add_bushing(c, nm, c->chassis, lca, lf, lca_axis, &front_spec)
                     : kc_add_ball(c, nm, c->chassis, lca, lf);
        ok |= idx < 0;
        if (bf) corner->bushing[0] = idx;
        snprintf(nm, sizeof nm, "lca_rear_bushing%s", sfx);
        idx = br ? kc_add_bushing(c, nm, c->chassis, lca, lr, lca_axis, &rear_spec) : kc_add_ball(c, nm, c->chassis, lca, lr);
        ok |= idx < 0;
        if (br) corner->bushing[1] = idx;
    }
    if (!two_link) {
        snprintf(nm, sizeof nm, "lca_ball_joint%s", sfx); ok |= kc_add_ball(c, nm, lca, up, lo) < 0;
    }
    snprintf(nm, sizeof nm, "strut_top_mount%s", sfx);
    if (kc_is_compliant_rate(c, v->front_bushings_top_mount_radial))
        corner->top_mount = kc_add_inline_spring(c, nm, up, c->chassis, sl, strut_dir, st,
                                                 v->front_bushings_top_mount_radial);
    else
        corner->top_mount = kc_add_inline(c, nm, up, c->chassis, sl, strut_dir, st);
    ok |= corner->top_mount < 0;
    if (kc_is_compliant_rate(c, v->front_bushings_top_mount_conical)) {
        snprintf(nm, sizeof nm, "top_mount_conical%s", sfx);
        ok |= kc_add_tilt_spring(c, nm, up, c->chassis, strut_dir, v->front_bushings_top_mount_conical) < 0;
    }
    if (!two_link) kc_local(c, up, lo, corner->ball_local);
    if (v->front_strut_friction > 0.0) {
        snprintf(nm, sizeof nm, "strut_friction%s", sfx);
        ok |= kc_add_friction(c, nm, up, c->chassis, sl, strut_dir, st, v->front_strut_friction,
                              v->front_strut_friction_rate) < 0;
    }
    snprintf(nm, sizeof nm, "tie_rod%s", sfx);
    if (kc_is_compliant_rate(c, v->front_steering_tie_rod_rate))
        *tie_rod = kc_add_spring(c, nm, rack, up, ti, to, v->front_steering_tie_rod_rate, v3_dist(ti, to), NULL, NULL);
    else
        *tie_rod = kc_add_distance(c, nm, rack, up, ti, to);
    ok |= *tie_rod < 0;
    snprintf(nm, sizeof nm, "coil_spring%s", sfx);
    KcStop bump = {v->front_bump_stop_length, v->front_bump_stop_rate, v->front_bump_stop_progression};
    KcStop rebound = {v->front_rebound_stop_length, v->front_rebound_stop_rate, v->front_rebound_stop_progression};
    /* A single-path top mount: the spring seats on it, so its axial rate acts in series with the coil. */
    double k_spring = v->front_spring_rate, k_axial = v->front_bushings_top_mount_axial;
    if (kc_is_compliant_rate(c, k_axial)) k_spring = k_spring * k_axial / (k_spring + k_axial);
    corner->spring = kc_add_spring(c, nm, c->chassis, up, st, ss, k_spring, v->front_spring_free_length,
                                   &bump, &rebound);
    kc_axle_from_toe_camber(corner->axle_local, v->front_wheel_toe, v->front_wheel_camber, side);
    snprintf(nm, sizeof nm, "tyre%s", sfx);
    double rates[6] = {v->front_tyre_longitudinal_rate, v->front_tyre_lateral_rate, v->front_tyre_vertical_rate,
                       v->front_tyre_lean_rate, 0.0, v->front_tyre_yaw_rate};
    corner->tyre = kc_add_tyre(c, nm, up, side, wc, corner->axle_local, v->front_tyre_unloaded_radius, rates);
    corner->hub = corner->tyre + 1;
    snprintf(nm, sizeof nm, "drop_link%s", sfx);
    *drop_link = kc_add_distance(c, nm, arb_half, up, ae, du);
    ok |= *drop_link < 0;
    snprintf(nm, sizeof nm, "weight_upright%s", sfx);
    ok |= kc_add_weight(c, nm, up, wc, v->front_unsprung_mass) < 0;
    if (!two_link) {
        snprintf(nm, sizeof nm, "weight_lca%s", sfx);
        ok |= kc_add_weight(c, nm, lca, ref, v->front_lca_mass) < 0;
    }
    if (ok || corner->spring < 0 || corner->tyre < 0) return -1;
    corner->side = side;
    corner->carrier = up;
    v3_copy(corner->wc_design, wc);
    return 0;
}

int kc_macpherson_build(KcBuildContext *c, const KcVehicleParams *v, KcCorner corners[2], KcSteering *steer)
{
    if (check_geometry(c, v)) return -1;
    /* Steering left turns the front of the left wheel to +y. With the steering arm behind the
     * wheel centre the rack must then move to -y, in front of it to +y. */
    double arm_dir = (HP(tierod_outer)[0] < HP(wheel_center)[0]) ? -1.0 : 1.0;
    steer->travel_per_rad = arm_dir * v->front_steering_rack_travel_per_rev / (2.0 * KC_PI);

    /* Anti-roll bar halves: each pivots on the body about the bar axis (a line parallel to y
     * through arb_pivot and its mirror image), through its body bushing and the bar centre. */
    int half[2];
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
    if (build_corner(c, v, 1, half[0], rack, &corners[0], &steer->tie_rod[0], &steer->drop_link[0])) return -1;
    if (build_corner(c, v, -1, half[1], rack, &corners[1], &steer->tie_rod[1], &steer->drop_link[1])) return -1;
    return 0;
}
