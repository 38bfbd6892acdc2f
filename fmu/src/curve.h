/* curve.h -- force-deflection tables: monotone piecewise-cubic force laws of bushing axes. */
#ifndef KC_CURVE_H
#define KC_CURVE_H

/* Points a table may hold (a file's half table of 32 pairs, mirrored about zero, gives 63). */
#define KC_CURVE_CAP 64

/* A force law f(x) through the points (x_k, f_k), x and f strictly increasing, (0, 0) among them.
 * Between the points it is the cubic Hermite interpolant with the Fritsch-Butland slopes (the
 * weighted harmonic mean of the neighbouring secants): C1, monotone and free of overshoot, so the
 * rate f' stays positive and Newton sees a smooth law. Beyond the table it goes on along the end
 * secants: a bushing does not lose its rate past the last measured point. The law is a potential
 * force (its energy is the integral of f), so a bushing built from such laws stays conservative. */
typedef struct KcCurve {
    int n;
    double x[KC_CURVE_CAP];
    double f[KC_CURVE_CAP];
    double m[KC_CURVE_CAP]; /* slopes at the points */
} KcCurve;

/* Takes the points (n in 2..KC_CURVE_CAP, already checked by the vehicle-file reader) and their slopes. */
void kc_curve_init(KcCurve *c, const double *x, const double *f, int n);

/* f(x), and the rate f'(x) in *rate. */
double kc_curve_eval(const KcCurve *c, double x, double *rate);

#endif
