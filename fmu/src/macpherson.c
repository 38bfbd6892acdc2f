/* macpherson.c -- MacPherson strut template. */
#include "macpherson.h"

#include <math.h>
#include <stdio.h>

#include "front_axle.h"
#include "linalg.h"
#include "lower_arm.h"

#define HP(name) v->front_hardpoints_##name
#define KEY(name) "front.hardpoints." #name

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
    return kc_front_arb_check(c, v);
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

    double strut_dir[3];
    v3_sub(strut_dir, st, sl);
    int ok = 0;
    /* Lower control arm pivots: bushings, or an ideal revolute (both ideal) or ball (one ideal). */
    KcBushingSpec front_spec = KC_BUSHING_SPEC(v->front_bushings_lca_front, "front.bushings.lca_front");
    KcBushingSpec rear_spec = KC_BUSHING_SPEC(v->front_bushings_lca_rear, "front.bushings.lca_rear");
    corner->bushing[0] = corner->bushing[1] = -1;
    corner->lower_links = 0;
    if (two_link)
        ok |= kc_two_link_build(c, v, side, up, corner) < 0;
    else
        ok |= kc_add_a_arm_pivots(c, "lca", sfx, lca, lf, lr, &front_spec, &rear_spec, corner->bushing) < 0;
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
    *tie_rod = kc_add_tie_rod(c, v, sfx, rack, up, ti, to);
    ok |= *tie_rod < 0;
    snprintf(nm, sizeof nm, "coil_spring%s", sfx);
    /* A single-path top mount: the spring seats on it, so its axial rate acts in series with the coil. */
    corner->spring = kc_add_front_spring(c, v, nm, c->chassis, up, st, ss, v->front_bushings_top_mount_axial);
    kc_add_front_wheel(c, v, sfx, up, wc, side, corner);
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
    int half[2];
    if (kc_front_arb_rack_build(c, v, half, steer)) return -1;
    int rack = steer->rack;
    if (build_corner(c, v, 1, half[0], rack, &corners[0], &steer->tie_rod[0], &steer->drop_link[0])) return -1;
    if (build_corner(c, v, -1, half[1], rack, &corners[1], &steer->tie_rod[1], &steer->drop_link[1])) return -1;
    return 0;
}
