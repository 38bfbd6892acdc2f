/* double_wishbone.c -- double wishbone front template (see double_wishbone.h). */
#include "double_wishbone.h"

#include <math.h>
#include <stdio.h>

#include "front_axle.h"
#include "linalg.h"

#define HP(name) v->front_hardpoints_##name
#define KEY(name) "front.hardpoints." #name

/* Distance of p from the line through a and b. */
static double off_line(const double a[3], const double b[3], const double p[3])
{
    double axis[3], rel[3], perp[3];
    v3_sub(axis, b, a);
    v3_normalize(axis, axis);
    v3_sub(rel, p, a);
    v3_cross(perp, axis, rel);
    return v3_norm(perp);
}

/* A point an arm (or the upright) must hold off a line: at least 20 mm from it. */
static int check_off_line(KcBuildContext *c, const double a[3], const double b[3], const double p[3], const char *key,
                          const char *what)
{
    double d = off_line(a, b, p);
    if (d >= 0.02) return 0;
    snprintf(c->err, c->errlen, "key '%s': %.1f mm from %s (expected at least 20 mm): the linkage cannot be "
             "assembled", key, d * 1e3, what);
    return -1;
}

static int check_geometry(KcBuildContext *c, const KcVehicleParams *v)
{
    if (v->front_lower_arm != KC_FRONT_LOWER_ARM_A_ARM) {
        snprintf(c->err, c->errlen, "key 'front.lower_arm': the DoubleWishbone front's lower arm is an A-arm "
                 "(expected a_arm or the key left out)");
        return -1;
    }
    /* Optional keys of the strut's top mount (the schema has no optional key of one template). */
    static const char *strut_keys[] = {"front.bushings.top_mount_axial_N_per_mm",
                                       "front.bushings.top_mount_conical_Nm_per_deg"};
    const double strut_values[] = {v->front_bushings_top_mount_axial, v->front_bushings_top_mount_conical};
    for (int k = 0; k < 2; k++)
        if (strut_values[k] != 0.0) {
            snprintf(c->err, c->errlen, "key '%s': a MacPhersonStrut key, not allowed for front.template "
                     "DoubleWishbone (it has no strut top mount; its coilover's mounts are "
                     "'front.bushings.coilover_mounts_axial_N_per_mm')", strut_keys[k]);
            return -1;
        }
    const double *left[] = {HP(lca_front), HP(lca_rear), HP(lca_outer), HP(uca_front), HP(uca_rear), HP(uca_outer),
                            HP(spring_upper), HP(spring_lower), HP(tierod_inner), HP(tierod_outer),
                            HP(wheel_center), HP(arb_pivot), HP(arb_arm_end), HP(droplink_upper)};
    const char *keys[] = {KEY(lca_front), KEY(lca_rear), KEY(lca_outer), KEY(uca_front), KEY(uca_rear),
                          KEY(uca_outer), KEY(spring_upper), KEY(spring_lower), KEY(tierod_inner),
                          KEY(tierod_outer), KEY(wheel_center), KEY(arb_pivot), KEY(arb_arm_end),
                          KEY(droplink_upper)};
    for (size_t i = 0; i < sizeof(left) / sizeof(left[0]); i++)
        if (kc_check_left(c, left[i], keys[i])) return -1;
    if (kc_check_distinct(c, HP(lca_front), KEY(lca_front), HP(lca_rear), KEY(lca_rear), 0.01,
                          "the lower control arm pivot axis")
        || kc_check_distinct(c, HP(uca_front), KEY(uca_front), HP(uca_rear), KEY(uca_rear), 0.01,
                             "the upper control arm pivot axis")
        || kc_check_distinct(c, HP(lca_outer), KEY(lca_outer), HP(uca_outer), KEY(uca_outer), 0.05,
                             "the steering axis (lower to upper ball joint)")
        || kc_check_distinct(c, HP(tierod_inner), KEY(tierod_inner), HP(tierod_outer), KEY(tierod_outer), 0.01,
                             "the tie rod")
        || kc_check_distinct(c, HP(spring_upper), KEY(spring_upper), HP(spring_lower), KEY(spring_lower), 0.01,
                             "the coilover"))
        return -1;
    int upper = v->front_coilover_arm == KC_FRONT_COILOVER_ARM_UPPER_ARM;
    if (check_off_line(c, HP(lca_front), HP(lca_rear), HP(lca_outer), KEY(lca_outer),
                       "the lower control arm pivot axis")
        || check_off_line(c, HP(uca_front), HP(uca_rear), HP(uca_outer), KEY(uca_outer),
                          "the upper control arm pivot axis")
        /* the tie rod turns the upright about the steering axis: its outer joint must lie off it */
        || check_off_line(c, HP(lca_outer), HP(uca_outer), HP(tierod_outer), KEY(tierod_outer),
                          "the steering axis (lower to upper ball joint)")
        /* the coilover's mount must swing with its arm, or the spring carries nothing */
        || check_off_line(c, upper ? HP(uca_front) : HP(lca_front), upper ? HP(uca_rear) : HP(lca_rear),
                          HP(spring_lower), KEY(spring_lower),
                          upper ? "the upper control arm pivot axis (front.coilover_arm upper_arm)"
                                : "the lower control arm pivot axis (front.coilover_arm lower_arm)"))
        return -1;
    return kc_front_arb_check(c, v);
}

static void centroid(double out[3], const double a[3], const double b[3], const double p[3])
{
    for (int i = 0; i < 3; i++) out[i] = (a[i] + b[i] + p[i]) / 3.0;
}

static int build_corner(KcBuildContext *c, const KcVehicleParams *v, int side, int arb_half, int rack,
                        KcCorner *corner, int *tie_rod, int *drop_link)
{
    const char *sfx = side > 0 ? "_FL" : "_FR";
    char nm[KC_NAME_LEN];
    double lf[3], lr[3], lo[3], uf[3], ur[3], uo[3], su[3], sl[3], ti[3], to[3], wc[3], du[3], ae[3], lref[3], uref[3];
    kc_mirror(lf, HP(lca_front), side);
    kc_mirror(lr, HP(lca_rear), side);
    kc_mirror(lo, HP(lca_outer), side);
    kc_mirror(uf, HP(uca_front), side);
    kc_mirror(ur, HP(uca_rear), side);
    kc_mirror(uo, HP(uca_outer), side);
    kc_mirror(su, HP(spring_upper), side);
    kc_mirror(sl, HP(spring_lower), side);
    kc_mirror(ti, HP(tierod_inner), side);
    kc_mirror(to, HP(tierod_outer), side);
    kc_mirror(wc, HP(wheel_center), side);
    kc_mirror(du, HP(droplink_upper), side);
    kc_mirror(ae, HP(arb_arm_end), side);
    centroid(lref, lf, lr, lo);
    centroid(uref, uf, ur, uo);

    snprintf(nm, sizeof nm, "lca%s", sfx);
    int lca = kc_add_body(c, nm, lref);
    snprintf(nm, sizeof nm, "uca%s", sfx);
    int uca = kc_add_body(c, nm, uref);
    snprintf(nm, sizeof nm, "upright%s", sfx);
    int up = kc_add_body(c, nm, wc);
    if (lca < 0 || uca < 0 || up < 0) return -1;

    int ok = 0, upper_bushing[2];
    /* Each arm on its two body pivots (bushings, or the ideal revolute or balls) and a ball joint on the
     * upright. The upper arm's bushings have no deflection outputs (the corner reports the lower arm's). */
    KcBushingSpec lf_spec = KC_BUSHING_SPEC(v->front_bushings_lca_front, "front.bushings.lca_front");
    KcBushingSpec lr_spec = KC_BUSHING_SPEC(v->front_bushings_lca_rear, "front.bushings.lca_rear");
    KcBushingSpec uf_spec = KC_BUSHING_SPEC(v->front_bushings_uca_front, "front.bushings.uca_front");
    KcBushingSpec ur_spec = KC_BUSHING_SPEC(v->front_bushings_uca_rear, "front.bushings.uca_rear");
    ok |= kc_add_a_arm_pivots(c, "lca", sfx, lca, lf, lr, &lf_spec, &lr_spec, corner->bushing) < 0;
    snprintf(nm, sizeof nm, "lca_ball_joint%s", sfx);
    ok |= kc_add_ball(c, nm, lca, up, lo) < 0;
    ok |= kc_add_a_arm_pivots(c, "uca", sfx, uca, uf, ur, &uf_spec, &ur_spec, upper_bushing) < 0;
    snprintf(nm, sizeof nm, "uca_ball_joint%s", sfx);
    ok |= kc_add_ball(c, nm, uca, up, uo) < 0;
    *tie_rod = kc_add_tie_rod(c, v, sfx, rack, up, ti, to);
    ok |= *tie_rod < 0;
    /* The coilover is a two-force member between its end mounts: their axial give acts in series with the
     * spring; the stops act on the same line (the spring's length), as the strut's. */
    snprintf(nm, sizeof nm, "coilover%s", sfx);
    int spring_arm = v->front_coilover_arm == KC_FRONT_COILOVER_ARM_UPPER_ARM ? uca : lca;
    corner->spring = kc_add_front_spring(c, v, nm, c->chassis, spring_arm, su, sl,
                                         v->front_bushings_coilover_mounts_axial);
    kc_add_front_wheel(c, v, sfx, up, wc, side, corner);
    snprintf(nm, sizeof nm, "drop_link%s", sfx);
    *drop_link = kc_add_distance(c, nm, arb_half, lca, ae, du);
    ok |= *drop_link < 0;
    snprintf(nm, sizeof nm, "weight_upright%s", sfx);
    ok |= kc_add_weight(c, nm, up, wc, v->front_unsprung_mass) < 0;
    snprintf(nm, sizeof nm, "weight_lca%s", sfx);
    ok |= kc_add_weight(c, nm, lca, lref, v->front_lca_mass) < 0;
    snprintf(nm, sizeof nm, "weight_uca%s", sfx);
    ok |= kc_add_weight(c, nm, uca, uref, v->front_uca_mass) < 0;
    if (ok || corner->spring < 0 || corner->tyre < 0) return -1;
    corner->side = side;
    corner->carrier = up;
    corner->top_mount = -1;
    corner->lower_links = 0;
    corner->axis_upper = 1;
    kc_local(c, up, lo, corner->ball_local);
    kc_local(c, up, uo, corner->upper_local);
    v3_copy(corner->wc_design, wc);
    return 0;
}

int kc_double_wishbone_build(KcBuildContext *c, const KcVehicleParams *v, KcCorner corners[2], KcSteering *steer)
{
    if (check_geometry(c, v)) return -1;
    int half[2];
    if (kc_front_arb_rack_build(c, v, half, steer)) return -1;
    if (build_corner(c, v, 1, half[0], steer->rack, &corners[0], &steer->tie_rod[0], &steer->drop_link[0])) return -1;
    if (build_corner(c, v, -1, half[1], steer->rack, &corners[1], &steer->tie_rod[1], &steer->drop_link[1])) return -1;
    return 0;
}
