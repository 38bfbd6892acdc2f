/* vehicle_model.c -- assembles the vehicle body, both axles and the mass distribution. */
#include "vehicle_model.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "double_wishbone.h"
#include "linalg.h"
#include "multilink.h"
#include "solid_axle.h"
#include "steering.h"
#include "twistbeam.h"

static int build(KcVehicleModel *vm, KcBuildContext *cx, const KcVehicleParams *p, char *err, size_t errlen)
{
    KcSystem *s = &vm->sys;

    /* Rig centre: midway between the axles, on the centre line, at ground height. */
    double centre[3] = {0.5 * (p->front_hardpoints_wheel_center[0] + p->rear_hardpoints_wheel_center[0]), 0.0, 0.0};
    vm->chassis = kc_add_body(cx, "body", centre);
    if (vm->chassis < 0) return -1;
    s->body[vm->chassis].kind = KC_BODY_TABLE;
    cx->chassis = vm->chassis;
    switch (p->front_template) {
    case KC_FRONT_TEMPLATE_MACPHERSONSTRUT:
        if (kc_macpherson_build(cx, p, &vm->corner[KC_FL], &vm->steering)) return -1;
        break;
    case KC_FRONT_TEMPLATE_DOUBLEWISHBONE:
        if (kc_double_wishbone_build(cx, p, &vm->corner[KC_FL], &vm->steering)) return -1;
        break;
    default:
        snprintf(err, errlen, "key 'front.template': unsupported suspension template");
        return -1;
    }
    switch (p->rear_template) {
    case KC_REAR_TEMPLATE_TWISTBEAM:
        if (kc_twistbeam_build(cx, p, &vm->corner[KC_RL])) return -1;
        break;
    case KC_REAR_TEMPLATE_MULTILINK:
        if (kc_multilink_build(cx, p, &vm->corner[KC_RL])) return -1;
        break;
    case KC_REAR_TEMPLATE_SOLIDAXLE:
        if (kc_solid_axle_build(cx, p, &vm->corner[KC_RL])) return -1;
        break;
    default:
        snprintf(err, errlen, "key 'rear.template': unsupported suspension template");
        return -1;
    }

    /* Sprung mass and its centre of gravity follow from the whole-vehicle values. */
    double m_unsprung = 0.0, moment[3] = {0.0, 0.0, 0.0};
    for (int e = 0; e < s->nel; e++) {
        const KcElement *el = &s->el[e];
        if (el->kind != KC_EL_POINTLOAD) continue;
        double x[3], m = -el->ai[2] / KC_GRAVITY;
        kc_body_point(&s->body[el->bi], el->ri, x);
        m_unsprung += m;
        v3_axpy(moment, m, x);
    }
    vm->total_mass = p->mass_total;
    vm->sprung_mass = p->mass_total - m_unsprung;
    if (vm->sprung_mass <= 0.05 * p->mass_total) {
        snprintf(err, errlen, "key 'mass.total_kg': %.1f kg leaves %.1f kg for the body after the unsprung and arm "
                 "masses (expected a body mass of at least 5 %% of the total)", p->mass_total, vm->sprung_mass);
        return -1;
    }
    double cog[3] = {p->mass_cog_x, p->mass_cog_y, p->mass_cog_z};
    for (int i = 0; i < 3; i++) vm->sprung_cog[i] = (p->mass_total * cog[i] - moment[i]) / vm->sprung_mass;
    if (kc_add_weight(cx, "weight_body", vm->chassis, vm->sprung_cog, vm->sprung_mass) < 0) return -1;
    return 0;
}

int kc_vehicle_build(KcVehicleModel *vm, const KcVehicleParams *p, int kinematic, const KcMemory *mem, char *err,
                     size_t errlen)
{
    memset(vm, 0, sizeof(*vm));
    vm->sys.fd_step = 1e-6;
    vm->sys.grow = mem;
    KcBuildContext c = {.sys = &vm->sys, .gravity = KC_GRAVITY, .kinematic = kinematic, .err = err, .errlen = errlen};
    int rc = build(vm, &c, p, err, errlen);
    kc_build_context_release(&c);
    if (rc) kc_sys_release_growing(&vm->sys);
    return rc;
}

int kc_vehicle_stop_news(KcVehicleModel *vm, char *msg, size_t len)
{
    KcSteering *st = &vm->steering;
    const KcElement *drive = &vm->sys.el[st->drive];
    double s = kc_rack_drive_slide(drive, &vm->sys.body[drive->bi], &vm->sys.body[drive->bj]);
    int contact = kc_rack_stop_contact(drive, s), news = contact != 0 && contact != st->stop_contact;
    st->stop_contact = contact;
    if (!news) return 0;
    double torque, assist, angle;
    kc_rack_drive_results(drive, s, &torque, &assist, &angle);
    char load[96];
    if (kc_rack_drive_rows(drive)) /* rigid column or locked rack: held there, the stop carries nothing */
        snprintf(load, sizeof load, "held there (the handwheel asks for %+.1f mm)", drive->L0 * angle * 1e3);
    else
        snprintf(load, sizeof load, "stop force %.0f N", fabs(kc_rack_stop_force(drive, s)));
    snprintf(msg, len, "the steering rack is on its travel stop at %+.1f mm of travel (key "
             "'front.steering.rack_stop.travel_mm' = %.1f mm), %s; handwheel angle %.4g rad, torque %.4g N.m: "
             "results beyond steering lock", s * 1e3, drive->bump.length * 1e3, load, angle, torque);
    return 1;
}
