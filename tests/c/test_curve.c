/* test_curve.c -- prints the force law of a table at query points, for tests/test_fmu_bushing_curves.py.
 *
 * Usage: test_curve N x_1 f_1 ... x_N f_N q_1 q_2 ...   prints "q f(q) f'(q)" per query point. */
#include <stdio.h>
#include <stdlib.h>

#include "curve.h"

int main(int argc, char **argv)
{
    double x[KC_CURVE_CAP], f[KC_CURVE_CAP];
    KcCurve c;
    if (argc < 2) return 2;
    int n = atoi(argv[1]);
    if (n < 2 || n > KC_CURVE_CAP || argc < 2 + 2 * n) return 2;
    for (int k = 0; k < n; k++) {
        x[k] = strtod(argv[2 + 2 * k], NULL);
        f[k] = strtod(argv[3 + 2 * k], NULL);
    }
    kc_curve_init(&c, x, f, n);
    for (int i = 2 + 2 * n; i < argc; i++) {
        double q = strtod(argv[i], NULL), rate;
        double v = kc_curve_eval(&c, q, &rate);
        printf("%.17g %.17g %.17g\n", q, v, rate);
    }
    return 0;
}
