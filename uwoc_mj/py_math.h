/* CPython's own float arithmetic where it is not the C library's, for the compiled pieces
   that must give a Python reference's numbers bit for bit (include after Python.h and
   math.h). */
#ifndef UWOC_PY_MATH_H
#define UWOC_PY_MATH_H

/* CPython's math.atan2 (Modules/mathmodule.c, m_atan2). */
static double py_atan2(double y, double x) {
  if (isnan(x) || isnan(y)) return Py_NAN;
  if (isinf(y)) {
    if (isinf(x)) {
      if (copysign(1., x) == 1.) return copysign(0.25 * M_PI, y);
      return copysign(0.75 * M_PI, y);
    }
    return copysign(0.5 * M_PI, y);
  }
  if (isinf(x) || y == 0.) {
    if (copysign(1., x) == 1.) return copysign(0., y);
    return copysign(M_PI, y);
  }
  return atan2(y, x);
}

#endif
