/* lower_arm.c -- the MacPherson strut's two-link lower arm (see lower_arm.h). */
#include "lower_arm.h"

#include <math.h>
#include <stdio.h>

#include "linalg.h"

#define HP(name) v->front_hardpoints_##name
#define KEY(name) "front.hardpoints." #name

/* One link of the vehicle file: its body end, its end on the upright and its inner bushing. */
typedef struct Link {
    const char *name;
    const double *inner, *outer;
    const char *inner_key, *outer_key;
    KcBushingSpec spec;
} Link;

static void file_links(const KcVehicleParams *v, Link out[2])
{
    out[0] = (Link){"front", HP(lca_front), HP(front_link_outer), KEY(lca_front), KEY(front_link_outer),
                    KC_BUSHING_SPEC(v->front_bushings_lca_front, "front.bushings.lca_front")};
    out[1] = (Link){"rear", HP(lca_rear), HP(rear_link_outer), KEY(lca_rear), KEY(rear_link_outer),
                    KC_BUSHING_SPEC(v->front_bushings_lca_rear, "front.bushings.lca_rear")};
}

int kc_lower_arm_is_two_link(const KcVehicleParams *v)
{
    return v->front_lower_arm == KC_FRONT_LOWER_ARM_TWO_LINK;
}

static int has_rate(const KcBushingSpec *b, int k)
{
    return b->rate[k] > 0.0 || (b->curve[k] != NULL && b->curve[k]->n > 0);
}

int kc_two_link_check(KcBuildContext *c, const KcVehicleParams *v)
{
    Link link[2];
    double u[2][3], axis[3];
    file_links(v, link);
    v3_sub(axis, HP(lca_front), HP(lca_rear));
    v3_normalize(axis, axis);
    for (int k = 0; k < 2; k++) {
        char what[32];
        snprintf(what, sizeof what, "the %s link", link[k].name);
        if (kc_check_left(c, link[k].outer, link[k].outer_key)
            || kc_check_distinct(c, link[k].inner, link[k].inner_key, link[k].outer, link[k].outer_key, 0.01, what))
            return -1;
        v3_sub(u[k], link[k].outer, link[k].inner);
        v3_normalize(u[k], u[k]);
        if (!kc_is_compliant(c, &link[k].spec)) continue;
        /* Spin about the link's own line turns the bushing partly about its axis (torsion), partly across
         * it (conical); nothing else holds a link between a bushing and a ball joint from spinning. */
        double along = v3_dot(u[k], axis), across[3];
        v3_cross(across, u[k], axis);
        if (!((has_rate(&link[k].spec, 2) && fabs(along) > 0.01) || (has_rate(&link[k].spec, 3) && v3_norm(across) > 0.01))) {
            snprintf(c->err, c->errlen, "key '%s': the %s link's inner bushing needs a torsional or conical rate (or "
                     "table) that holds the link from spinning about its own line (%.1f deg from the bushing axis): "
                     "give '%s.torsional_Nm_per_deg' or '%s.conical_Nm_per_deg'", link[k].spec.key, link[k].name,
                     acos(fmin(1.0, fabs(along))) * 180.0 / KC_PI, link[k].spec.key, link[k].spec.key);
            return -1;
        }
    }
    double cross[3];
    v3_cross(cross, u[0], u[1]);
    if (v3_norm(cross) < sin(3.0 * KC_PI / 180.0)) {
        snprintf(c->err, c->errlen, "keys '%s' and '%s': the front and rear links are %.2f deg apart (expected at "
                 "least 3 deg): together they cannot hold the upright's lower end", KEY(front_link_outer),
                 KEY(rear_link_outer), asin(fmin(1.0, v3_norm(cross))) * 180.0 / KC_PI);
        return -1;
    }
    return 0;
}

int kc_two_link_build(KcBuildContext *c, const KcVehicleParams *v, int side, int up, KcCorner *corner)
{
    const char *sfx = side > 0 ? "_FL" : "_FR";
    Link link[2];
    double in[2][3], out[2][3], len[2], axis[3];
    file_links(v, link);
    for (int k = 0; k < 2; k++) {
        kc_mirror(in[k], link[k].inner, side);
        kc_mirror(out[k], link[k].outer, side);
        len[k] = v3_dist(in[k], out[k]);
    }
    v3_sub(axis, in[0], in[1]); /* the A-arm's pivot axis */
    corner->lower_links = 2;
    for (int k = 0; k < 2; k++) {
        char nm[KC_NAME_LEN];
        double mass = v->front_lca_mass * len[k] / (len[0] + len[1]);
        corner->bushing[k] = -1;
        if (kc_is_compliant(c, &link[k].spec)) {
            double mid[3];
            snprintf(nm, sizeof nm, "%s_link%s", link[k].name, sfx);
            int b = kc_add_body(c, nm, in[k]); /* its reference point is its inner end (kc_corner_axis_lower_point) */
            if (b < 0) return -1;
            snprintf(nm, sizeof nm, "%s_link_bushing%s", link[k].name, sfx);
            corner->bushing[k] = kc_add_bushing(c, nm, c->chassis, b, in[k], axis, &link[k].spec);
            snprintf(nm, sizeof nm, "%s_link_ball_joint%s", link[k].name, sfx);
            corner->lower_link[k] = kc_add_ball(c, nm, b, up, out[k]);
            for (int i = 0; i < 3; i++) mid[i] = 0.5 * (in[k][i] + out[k][i]);
            snprintf(nm, sizeof nm, "weight_%s_link%s", link[k].name, sfx);
            if (corner->bushing[k] < 0 || corner->lower_link[k] < 0 || kc_add_weight(c, nm, b, mid, mass) < 0) return -1;
        } else {
            /* Ball joints at both ends: the link's length is all it holds, and its spin is no motion of the
             * linkage. Its weight, uniform along it, loads each end with half (exact in statics: the axial
             * force along it is the joint's). */
            snprintf(nm, sizeof nm, "%s_link%s", link[k].name, sfx);
            corner->lower_link[k] = kc_add_distance(c, nm, c->chassis, up, in[k], out[k]);
            if (corner->lower_link[k] < 0) return -1;
            snprintf(nm, sizeof nm, "weight_%s_link_inner%s", link[k].name, sfx);
            if (kc_add_weight(c, nm, c->chassis, in[k], 0.5 * mass) < 0) return -1;
            snprintf(nm, sizeof nm, "weight_%s_link_outer%s", link[k].name, sfx);
            if (kc_add_weight(c, nm, up, out[k], 0.5 * mass) < 0) return -1;
        }
    }
    return 0;
}

void kc_corner_axis_lower_point(const KcSystem *s, const KcCorner *cn, const double top[3], double out[3])
{
    if (cn->lower_links < 2) {
        kc_body_point(&s->body[cn->carrier], cn->ball_local, out);
        return;
    }
    double in[2][3], ex[2][3], u[2][3];
    for (int k = 0; k < 2; k++) {
        const KcElement *e = &s->el[cn->lower_link[k]];
        kc_body_point(&s->body[e->bj], e->rj, ex[k]);
        if (e->kind == KC_EL_DISTANCE)
            kc_body_point(&s->body[e->bi], e->ri, in[k]);
        else
            v3_copy(in[k], s->body[e->bi].p); /* a link body: its reference point is its inner end */
        v3_sub(u[k], ex[k], in[k]);
    }
    /* Turning about a line that meets a link's line moves that link's outer joint across the link: its
     * length holds. Every line from top meeting link 0 lies in the plane through top and link 0; the one
     * meeting link 1 as well passes where link 1 crosses that plane. */
    double r[3], n[3], d[3];
    v3_sub(r, ex[0], top);
    v3_cross(n, u[0], r);
    v3_sub(d, ex[1], top);
    double den = v3_dot(n, u[1]);
    if (!(fabs(den) > 1e-9 * v3_norm(n) * v3_norm(u[1]))) {
        v3_copy(out, ex[0]); /* link 1 parallel to that plane: no line from top meets both links */
        return;
    }
    v3_copy(out, ex[1]);
    v3_axpy(out, -v3_dot(n, d) / den, u[1]);
}
