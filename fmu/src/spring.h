/* spring.h -- axial springs (coil springs, stops, compliant tie rods). */
#ifndef KC_SPRING_H
#define KC_SPRING_H

#include "element.h"

void kc_spring_axial(KcElement *e, const KcBody *bi, const KcBody *bj, double w[12], int want_results);

#endif
