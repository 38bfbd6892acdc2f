/* test_bushing_law.c -- the force of one 6-DOF bushing with a radial table, for deflections in
 * different directions of the radial plane (tests/test_fmu_bushing_curves.py).
 *
 *   test_bushing_law R_MM ANGLE_DEG...   prints "angle |F| angle_of_F" per angle: body j displaced by
 *   R_MM in the radial plane (bushing axis x) at that angle, the table below on both radial axes. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bushing.h"
#include "curve.h"

int main(int argc, char **argv)
{
    if (argc < 3) return 2;
    /* A progressive half table, mirrored: f(r) = 2000 r (1 + (r / 1 mm)^2), r in m, f in N. */
    double x[9], f[9];
    for (int k = 0; k < 9; k++) {
        double r = (k - 4) * 0.5e-3;
        x[k] = r;
        f[k] = 2e6 * r * (1.0 + (r / 1e-3) * (r / 1e-3));
    }
    KcCurve curves[1];
    kc_curve_init(&curves[0], x, f, 9);
    KcElement e;
    memset(&e, 0, sizeof e);
    e.kind = KC_EL_BUSHING;
    e.rate[0] = 1e6;
    e.rate[3] = e.rate[4] = e.rate[5] = 100.0;
    e.curve[1] = e.curve[2] = 1;
    KcBody bi, bj;
    memset(&bi, 0, sizeof bi);
    memset(&bj, 0, sizeof bj);
    for (int k = 0; k < 9; k += 4) bi.R[k] = bj.R[k] = e.frame_i[k] = e.frame_j[k] = 1.0;
    double radius = atof(argv[1]) * 1e-3;
    for (int i = 2; i < argc; i++) {
        double a = atof(argv[i]) * 3.14159265358979323846 / 180.0, w[12] = {0};
        bj.p[0] = 0.0;
        bj.p[1] = radius * cos(a);
        bj.p[2] = radius * sin(a);
        kc_bushing_eval(&e, &bi, &bj, curves, w, 0);
        double fy = w[7], fz = w[8]; /* on j */
        printf("%s %.17g %.17g\n", argv[i], sqrt(fy * fy + fz * fz), atan2(-fz, -fy) * 180.0 / 3.14159265358979323846);
    }
    return 0;
}
