/* spring.h -- axial springs (coil springs, stops, tie rods, drop links) and torsion springs. */
#ifndef KC_SPRING_H
#define KC_SPRING_H

#include "element.h"

void kc_spring_axial(KcElement *e, const KcBody *bi, const KcBody *bj, double w[12], int want_results);
void kc_spring_torsion(KcElement *e, const KcBody *bi, const KcBody *bj, double w[12], int want_results);

#endif
