/* multilink.c -- five-link rear template (see multilink.h).
 *
 * Each link is a rod from a body point to an upright point. On the compliant car it is a body of its own
 * with a bushing at each end whose axis is the eye bushing's bolt: horizontal and across the link (the
 * link's axial load is radial in the bushing, its swing in bump torsional, its turn about its own length
 * conical). On the kinematic car (or where both ends are ideal) it is a distance joint between the body
 * and the upright: a ball at either end, its spin about its length being nobody's business. A link that
 * carries the spring or the drop link must be a body even then: ball joints at both ends, and at its body
 * end a second distance joint a short arm off the link that keeps it from spinning about its length (with
 * the ball there, a universal joint to first order).
 *
 * Two links with the same upright point (within 1 mm) are one A-arm (a 4.5-link): one body pivoting on its
 * two body points as the front A-arms do (kc_add_a_arm_pivots: bushings along the pivot axis, an ideal
 * revolute when both are ideal) and one joint on the upright: both links' upright bushings when both are
 * compliant, else one ball joint. On the kinematic car with no spring or drop link on it, it is the two
 * distance joints (the same constraints). */
#include "multilink.h"

#include <math.h>
#include <stdio.h>

#include "front_axle.h"
#include "linalg.h"
#include "rear_axle.h"

#define ML(name) v->rear_multilink_##name
#define NLINK 5
#define SHARED_POINT 0.001  /* upright points closer than this are one joint */
#define SPIN_ARM 0.1        /* arm (m) of the spin lock's distance joint off a link's body end */

/* Links by role, in the order of rear.multilink.spring_on's values (that key's index is the link's). */
static const char *const role[NLINK] = {"lower_front", "lower_rear", "upper_front", "upper_rear", "toe_link"};
#define ON_UPRIGHT NLINK

typedef struct {
    double body[3], upright[3]; /* left side, design frame */
    KcBushingSpec spec[2];      /* body end, upright end */
    double mass;
    char key[2][64];            /* the hardpoint keys */
    char bkey[2][64];           /* the bushing keys */
} Link;

#define LINK_BUSHING(prefix, keytext)                                                                           \
    ((KcBushingSpec){{prefix##_axial, prefix##_radial, prefix##_torsional, prefix##_conical},                   \
                     {NULL, NULL, NULL, NULL}, prefix##_damping_time, {0.0, 0.0}, {0.0, 0.0}, keytext})

static void set_keys(Link *l, int k)
{
    snprintf(l->key[0], sizeof l->key[0], "rear.multilink.hardpoints.%s_body", role[k]);
    snprintf(l->key[1], sizeof l->key[1], "rear.multilink.hardpoints.%s_upright", role[k]);
    snprintf(l->bkey[0], sizeof l->bkey[0], "rear.multilink.bushings.%s_body", role[k]);
    snprintf(l->bkey[1], sizeof l->bkey[1], "rear.multilink.bushings.%s_upright", role[k]);
}

#define FILL(k, r)                                                                                              \
    do {                                                                                                        \
        Link *l = &link[k];                                                                                     \
        set_keys(l, k);                                                                                         \
        v3_copy(l->body, ML(hardpoints_##r##_body));                                                            \
        v3_copy(l->upright, ML(hardpoints_##r##_upright));                                                      \
        l->spec[0] = LINK_BUSHING(v->rear_multilink_bushings_##r##_body, l->bkey[0]);                                         \
        l->spec[1] = LINK_BUSHING(v->rear_multilink_bushings_##r##_upright, l->bkey[1]);                                      \
        l->mass = ML(r##_mass);                                                                                 \
    } while (0)

static void read_links(const KcVehicleParams *v, Link link[NLINK])
{
    FILL(0, lower_front);
    FILL(1, lower_rear);
    FILL(2, upper_front);
    FILL(3, upper_rear);
    FILL(4, toe_link);
}

/* partner[k]: the link sharing link k's upright point, or -1. */
static int find_partners(KcBuildContext *c, const Link link[NLINK], int partner[NLINK])
{
    for (int k = 0; k < NLINK; k++) partner[k] = -1;
    for (int i = 0; i < NLINK; i++)
        for (int j = i + 1; j < NLINK; j++) {
            if (v3_dist(link[i].upright, link[j].upright) >= SHARED_POINT) continue;
            if (partner[i] >= 0 || partner[j] >= 0) {
                int other = partner[i] >= 0 ? partner[i] : partner[j];
                snprintf(c->err, c->errlen, "keys '%s', '%s' and '%s': three links share one upright point "
                         "(expected at most two, an A-arm)", link[i].key[1], link[j].key[1], link[other].key[1]);
                return -1;
            }
            partner[i] = j;
            partner[j] = i;
        }
    return 0;
}

/* Whether the five link lines locate the upright: the normalised Gram determinant of their Pluecker rows
 * (direction, moment about the wheel centre per metre) stays clear of zero. */
static double locating_measure(const Link link[NLINK], const double wc[3])
{
    double J[NLINK][6], G[NLINK][NLINK];
    for (int k = 0; k < NLINK; k++) {
        double e[3], r[3], m[3];
        v3_sub(e, link[k].upright, link[k].body);
        v3_normalize(e, e);
        v3_sub(r, link[k].upright, wc);
        v3_cross(m, r, e);
        double n = sqrt(1.0 + v3_dot(m, m));
        for (int q = 0; q < 3; q++) {
            J[k][q] = e[q] / n;
            J[k][3 + q] = m[q] / n;
        }
    }
    for (int i = 0; i < NLINK; i++)
        for (int j = 0; j < NLINK; j++) {
            G[i][j] = 0.0;
            for (int q = 0; q < 6; q++) G[i][j] += J[i][q] * J[j][q];
        }
    double det = 1.0;
    for (int p = 0; p < NLINK; p++) { /* Cholesky pivots of the Gram matrix */
        double d = G[p][p];
        if (d <= 0.0) return 0.0;
        det *= d;
        for (int i = p + 1; i < NLINK; i++) {
            double f = G[i][p] / d;
            for (int j = p; j < NLINK; j++) G[i][j] -= f * G[p][j];
        }
    }
    return det;
}

static int refuse_twistbeam_keys(KcBuildContext *c, const KcVehicleParams *v)
{
    /* Optional keys of the twist beam's pivot bushing (the schema has no optional key of one template). */
    static const char *const keys[] = {
        "rear.bushings.pivot.axial_curve", "rear.bushings.pivot.radial_curve", "rear.bushings.pivot.torsional_curve",
        "rear.bushings.pivot.conical_curve", "rear.bushings.pivot.friction_N",
        "rear.bushings.pivot.friction_rate_N_per_mm", "rear.bushings.pivot.rotational_friction_Nm",
        "rear.bushings.pivot.rotational_friction_rate_Nm_per_deg"};
    const int given[] = {v->rear_bushings_pivot_axial_curve.n > 0, v->rear_bushings_pivot_radial_curve.n > 0,
                         v->rear_bushings_pivot_torsional_curve.n > 0, v->rear_bushings_pivot_conical_curve.n > 0,
                         v->rear_bushings_pivot_friction != 0.0, v->rear_bushings_pivot_friction_rate != 0.0,
                         v->rear_bushings_pivot_rotational_friction != 0.0,
                         v->rear_bushings_pivot_rotational_friction_rate != 0.0};
    for (size_t k = 0; k < sizeof given / sizeof given[0]; k++)
        if (given[k]) {
            snprintf(c->err, c->errlen, "key '%s': a TwistBeam key, not allowed for rear.template MultiLink (its "
                     "links' bushings are 'rear.multilink.bushings.*')", keys[k]);
            return -1;
        }
    return 0;
}

static int check_geometry(KcBuildContext *c, const KcVehicleParams *v, const Link link[NLINK], const int partner[NLINK])
{
    if (refuse_twistbeam_keys(c, v)) return -1;
    for (int k = 0; k < NLINK; k++) {
        if (kc_check_left(c, link[k].body, link[k].key[0]) || kc_check_left(c, link[k].upright, link[k].key[1])
            || kc_check_distinct(c, link[k].body, link[k].key[0], link[k].upright, link[k].key[1], 0.05,
                                 "the link"))
            return -1;
        int j = partner[k];
        if (j > k && kc_check_distinct(c, link[k].body, link[k].key[0], link[j].body, link[j].key[0], 0.01,
                                       "the A-arm's pivot axis (two links sharing their upright point)"))
            return -1;
    }
    const double *pts[] = {v->rear_hardpoints_wheel_center, v->rear_hardpoints_spring_upper,
                           v->rear_hardpoints_spring_lower, ML(hardpoints_arb_pivot), ML(hardpoints_arb_arm_end),
                           ML(hardpoints_droplink_lower)};
    const char *keys[] = {"rear.hardpoints.wheel_center", "rear.hardpoints.spring_upper",
                          "rear.hardpoints.spring_lower", "rear.multilink.hardpoints.arb_pivot",
                          "rear.multilink.hardpoints.arb_arm_end", "rear.multilink.hardpoints.droplink_lower"};
    for (size_t i = 0; i < sizeof pts / sizeof pts[0]; i++)
        if (kc_check_left(c, pts[i], keys[i])) return -1;
    if (kc_check_distinct(c, v->rear_hardpoints_spring_upper, keys[1], v->rear_hardpoints_spring_lower, keys[2], 0.01,
                          "the coil spring"))
        return -1;
    if (kc_check_stop_lengths(c, "rear", v->rear_bump_stop_length, v->rear_rebound_stop_length)) return -1;
    double g = locating_measure(link, v->rear_hardpoints_wheel_center);
    if (g < 1e-8) {
        snprintf(c->err, c->errlen, "keys 'rear.multilink.hardpoints.*': the five link lines do not locate the "
                 "upright (their lines are dependent: Gram measure %.3g, expected at least 1e-8)", g);
        return -1;
    }
    /* No bar (rate 0): its points are not used. */
    if (ML(anti_roll_bar_torsional_rate) > 0.0
        && kc_check_anti_roll_bar(c, ML(anti_roll_bar_torsional_rate), ML(hardpoints_arb_pivot),
                                  ML(hardpoints_arb_arm_end), ML(hardpoints_droplink_lower), keys[3], keys[4], keys[5]))
        return -1;
    return 0;
}

/* The eye bushing's axis of a link from a to b: horizontal and across the link. */
static void eye_axis(double out[3], const double a[3], const double b[3])
{
    double e[3], z[3] = {0.0, 0.0, 1.0}, x[3] = {1.0, 0.0, 0.0};
    v3_sub(e, b, a);
    v3_normalize(e, e);
    v3_cross(out, e, z);
    if (v3_norm(out) < 0.1) v3_cross(out, e, x); /* a near-vertical link */
    v3_normalize(out, out);
}

/* A link body's spin about its own length must be held: by a compliant end's conical rate, or the lock. */
static int check_spin_held(KcBuildContext *c, const Link *l, const int compliant[2])
{
    /* A link in two bushings: along the bushings' axis (across the link) and radially (along it) only they
     * hold it, so each direction needs a rate at one end at least. */
    static const char *const direction[2] = {"axial_N_per_mm", "radial_N_per_mm"};
    for (int r = 0; r < 2 && compliant[0] && compliant[1]; r++)
        if (l->spec[0].rate[r] <= 0.0 && l->spec[1].rate[r] <= 0.0) {
            snprintf(c->err, c->errlen, "keys '%s.%s' and '%s.%s': both 0: expected > 0 at one end at least "
                     "(nothing else holds the link there)", l->bkey[0], direction[r], l->bkey[1], direction[r]);
            return -1;
        }
    for (int e = 0; e < 2; e++)
        if (compliant[e] && l->spec[e].rate[3] <= 0.0) {
            snprintf(c->err, c->errlen, "key '%s.conical_Nm_per_deg': 0, with the bushing's other rates not: "
                     "expected > 0 (the link's turn about its own length is conical in its end bushings)",
                     l->bkey[e]);
            return -1;
        }
    return 0;
}

/* A single link as a body (ref its mid-point): bushing or ball at each end, the spin lock where no end is a
 * bushing. body_bushing: the body-end bushing element or -1. Returns the link body or -1. */
static int add_link_body(KcBuildContext *c, const Link *l, int k, const char *sfx, int up, const double pb[3],
                         const double pu[3], int *body_bushing)
{
    char nm[KC_NAME_LEN];
    double mid[3], axis[3];
    for (int q = 0; q < 3; q++) mid[q] = 0.5 * (pb[q] + pu[q]);
    snprintf(nm, sizeof nm, "%s_link%s", role[k], sfx);
    int b = kc_add_body(c, nm, mid);
    if (b < 0) return -1;
    eye_axis(axis, pb, pu);
    int comp[2] = {kc_is_compliant(c, &l->spec[0]), kc_is_compliant(c, &l->spec[1])}, bad = 0;
    if (check_spin_held(c, l, comp)) return -1;
    snprintf(nm, sizeof nm, "%s_body_joint%s", role[k], sfx);
    int idx = comp[0] ? kc_add_bushing(c, nm, c->chassis, b, pb, axis, &l->spec[0]) : kc_add_ball(c, nm, c->chassis, b, pb);
    bad |= idx < 0;
    *body_bushing = comp[0] ? idx : -1;
    snprintf(nm, sizeof nm, "%s_upright_joint%s", role[k], sfx);
    bad |= (comp[1] ? kc_add_bushing(c, nm, b, up, pu, axis, &l->spec[1]) : kc_add_ball(c, nm, b, up, pu)) < 0;
    if (!comp[0] && !comp[1]) {
        /* Q on the link a short arm along the eye axis from its body end, held at its distance from R on the
         * body, R off Q across both the link and the axis: blocks the turn about the link's length only. */
        double e[3], d[3], q[3], r[3];
        v3_sub(e, pu, pb);
        v3_normalize(e, e);
        v3_cross(d, e, axis);
        for (int i = 0; i < 3; i++) {
            q[i] = pb[i] + SPIN_ARM * axis[i];
            r[i] = q[i] + SPIN_ARM * d[i];
        }
        snprintf(nm, sizeof nm, "%s_spin_lock%s", role[k], sfx);
        bad |= kc_add_distance(c, nm, c->chassis, b, r, q) < 0;
    }
    snprintf(nm, sizeof nm, "weight_%s_link%s", role[k], sfx);
    bad |= kc_add_weight(c, nm, b, mid, l->mass) < 0;
    return bad ? -1 : b;
}

/* Links i and j sharing their upright point p as one A-arm body. Returns the arm or -1. */
static int add_a_arm(KcBuildContext *c, const Link link[NLINK], int i, int j, const char *sfx, int up,
                     const double bi[3], const double bj[3], const double p[3], int bushing[2])
{
    char nm[KC_NAME_LEN];
    double ref[3];
    for (int q = 0; q < 3; q++) ref[q] = (bi[q] + bj[q] + p[q]) / 3.0;
    snprintf(nm, sizeof nm, "%s_%s_arm%s", role[i], role[j], sfx);
    int arm = kc_add_body(c, nm, ref);
    if (arm < 0) return -1;
    snprintf(nm, sizeof nm, "%s_%s_arm", role[i], role[j]);
    if (kc_add_a_arm_pivots(c, nm, sfx, arm, bi, bj, &link[i].spec[0], &link[j].spec[0], bushing)) return -1;
    int ci = kc_is_compliant(c, &link[i].spec[1]), cj = kc_is_compliant(c, &link[j].spec[1]), bad = 0;
    if (ci && cj) {
        const int pair[2] = {i, j};
        const double *inner[2] = {bi, bj};
        for (int n = 0; n < 2; n++) {
            double axis[3];
            eye_axis(axis, inner[n], p);
            snprintf(nm, sizeof nm, "%s_upright_joint%s", role[pair[n]], sfx);
            bad |= kc_add_bushing(c, nm, arm, up, p, axis, &link[pair[n]].spec[1]) < 0;
        }
    } else {
        snprintf(nm, sizeof nm, "%s_%s_ball_joint%s", role[i], role[j], sfx);
        bad |= kc_add_ball(c, nm, arm, up, p) < 0;
    }
    const int pair[2] = {i, j};
    const double *inner[2] = {bi, bj};
    for (int n = 0; n < 2; n++) {
        double mid[3];
        for (int q = 0; q < 3; q++) mid[q] = 0.5 * (inner[n][q] + p[q]);
        snprintf(nm, sizeof nm, "weight_%s_link%s", role[pair[n]], sfx);
        bad |= kc_add_weight(c, nm, arm, mid, link[pair[n]].mass) < 0;
    }
    return bad ? -1 : arm;
}

/* A link that is no body: a distance joint, its mass half on either end. */
static int add_link_rod(KcBuildContext *c, const Link *l, int k, const char *sfx, int up, const double pb[3],
                        const double pu[3])
{
    char nm[KC_NAME_LEN];
    int bad = 0;
    snprintf(nm, sizeof nm, "%s_link%s", role[k], sfx);
    bad |= kc_add_distance(c, nm, c->chassis, up, pb, pu) < 0;
    snprintf(nm, sizeof nm, "weight_%s_link%s", role[k], sfx);
    bad |= kc_add_weight(c, nm, up, pu, 0.5 * l->mass) < 0;
    snprintf(nm, sizeof nm, "weight_%s_link_inner%s", role[k], sfx);
    bad |= kc_add_weight(c, nm, c->chassis, pb, 0.5 * l->mass) < 0;
    return bad ? -1 : 0;
}

/* One corner's upright and links; part[k] the body link k's upright-side end moves with (the upright for a
 * rod). */
static int build_corner(KcBuildContext *c, const KcVehicleParams *v, const Link link[NLINK], const int partner[NLINK],
                        int side, KcCorner *corner, int part[NLINK + 1])
{
    const char *sfx = side > 0 ? "_RL" : "_RR";
    char nm[KC_NAME_LEN];
    double wc[3];
    kc_mirror(wc, v->rear_hardpoints_wheel_center, side);
    snprintf(nm, sizeof nm, "upright%s", sfx);
    int up = kc_add_body(c, nm, wc);
    if (up < 0) return -1;
    part[ON_UPRIGHT] = up;
    int carries[NLINK] = {0};
    if ((int)ML(spring_on) < NLINK) carries[ML(spring_on)] = 1;
    if (ML(anti_roll_bar_torsional_rate) > 0.0 && (int)ML(droplink_on) < NLINK) carries[ML(droplink_on)] = 1;
    int body_bushing[NLINK];
    for (int k = 0; k < NLINK; k++) body_bushing[k] = -1;
    for (int k = 0; k < NLINK; k++) {
        int j = partner[k];
        if (j >= 0 && j < k) continue; /* built with its partner */
        double pb[3], pu[3], pj[3];
        kc_mirror(pb, link[k].body, side);
        kc_mirror(pu, link[k].upright, side);
        int need = carries[k] || (!c->kinematic && (kc_is_compliant(c, &link[k].spec[0])
                                                    || kc_is_compliant(c, &link[k].spec[1])));
        if (j >= 0) {
            kc_mirror(pj, link[j].body, side);
            need |= carries[j] || (!c->kinematic && (kc_is_compliant(c, &link[j].spec[0])
                                                     || kc_is_compliant(c, &link[j].spec[1])));
            if (need) {
                int bush[2];
                int arm = add_a_arm(c, link, k, j, sfx, up, pb, pj, pu, bush);
                if (arm < 0) return -1;
                part[k] = part[j] = arm;
                body_bushing[k] = bush[0];
                body_bushing[j] = bush[1];
            } else {
                if (add_link_rod(c, &link[k], k, sfx, up, pb, pu) || add_link_rod(c, &link[j], j, sfx, up, pj, pu))
                    return -1;
                part[k] = part[j] = up;
            }
            continue;
        }
        if (need) {
            part[k] = add_link_body(c, &link[k], k, sfx, up, pb, pu, &body_bushing[k]);
            if (part[k] < 0) return -1;
        } else {
            if (add_link_rod(c, &link[k], k, sfx, up, pb, pu)) return -1;
            part[k] = up;
        }
    }
    double su[3], sl[3];
    kc_mirror(su, v->rear_hardpoints_spring_upper, side);
    kc_mirror(sl, v->rear_hardpoints_spring_lower, side);
    snprintf(nm, sizeof nm, "coil_spring%s", sfx);
    corner->spring = kc_add_rear_spring(c, v, nm, c->chassis, part[ML(spring_on)], su, sl);
    int bad = kc_add_rear_wheel(c, v, sfx, up, wc, side, corner);
    snprintf(nm, sizeof nm, "weight_upright%s", sfx);
    bad |= kc_add_weight(c, nm, up, wc, v->rear_unsprung_mass) < 0;
    if (bad || corner->spring < 0 || corner->tyre < 0) return -1;
    corner->side = side;
    corner->carrier = up;
    corner->top_mount = -1; /* not steered: no steering axis */
    corner->lower_links = 0;
    corner->axis_upper = 0;
    /* The rig's rear "pivot bushing" outputs: the lower front (trailing) link's body bushing, the one that
     * sits where a trailing arm's pivot would; the lower rear link's is the second (no outputs today). */
    corner->bushing[0] = body_bushing[0];
    corner->bushing[1] = body_bushing[1];
    v3_copy(corner->wc_design, wc);
    return 0;
}

int kc_multilink_build(KcBuildContext *c, const KcVehicleParams *v, KcCorner corners[2])
{
    Link link[NLINK];
    int partner[NLINK], part[2][NLINK + 1];
    read_links(v, link);
    if (find_partners(c, link, partner) || check_geometry(c, v, link, partner)) return -1;
    for (int k = 0; k < 2; k++)
        if (build_corner(c, v, link, partner, k == 0 ? 1 : -1, &corners[k], part[k])) return -1;
    if (ML(anti_roll_bar_torsional_rate) > 0.0) { /* drop links to the parts rear.multilink.droplink_on names */
        KcBushingSpec arb = LINK_BUSHING(v->rear_multilink_bushings_arb, "rear.multilink.bushings.arb");
        int to[2] = {part[0][ML(droplink_on)], part[1][ML(droplink_on)]};
        if (kc_add_rear_anti_roll_bar(c, ML(hardpoints_arb_pivot), ML(hardpoints_arb_arm_end),
                                      ML(hardpoints_droplink_lower), to, &arb, ML(anti_roll_bar_torsional_rate)))
            return -1;
    }
    return 0;
}
