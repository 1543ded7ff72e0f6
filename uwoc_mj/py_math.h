/* CPython's own float arithmetic where it is not the C library's, for the compiled pieces
   that must give a Python reference's numbers bit for bit (include after Python.h and
   math.h). */
#ifndef UWOC_PY_MATH_H
#define UWOC_PY_MATH_H

/* CPython's math.atan2 (Modules/mathmodule.c, m_atan2). */
/* Python's `x ** 2` on floats: the C library's pow, which CPython calls, and which differs
   in the last bit from the x * x a compiler folds pow(x, 2.0) into for about 1 x in 1000;
   the exponent read through a volatile keeps the call a call. */
static inline double py_square(double x) {
  volatile double two = 2.0;
  return pow(x, two);
}

static inline double py_atan2(double y, double x) {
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

/* math.hypot, CPython's own (not the C library's hypot), for a module's init to keep (a new
   reference; NULL with the error set). */
static inline PyObject* py_math_hypot(void) {
  PyObject* math = PyImport_ImportModule("math");
  if (math == NULL) return NULL;
  PyObject* hypot = PyObject_GetAttrString(math, "hypot");
  Py_DECREF(math);
  return hypot;
}

/* CPython's math.hypot(x, y) (its own, not the C library's hypot), by calling `hypot`, the
   math module's function, into out: 1, else 0 with the error set. */
static inline int py_call_hypot(PyObject* hypot, double x, double y, double* out) {
  PyObject* args[2] = {PyFloat_FromDouble(x), PyFloat_FromDouble(y)};
  PyObject* r = NULL;
  if (args[0] != NULL && args[1] != NULL) r = PyObject_Vectorcall(hypot, args, 2, NULL);
  Py_XDECREF(args[0]);
  Py_XDECREF(args[1]);
  if (r == NULL) return 0;
  *out = PyFloat_AsDouble(r);
  Py_DECREF(r);
  return !(*out == -1.0 && PyErr_Occurred());
}

#endif
