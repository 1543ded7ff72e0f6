/*
  The Python module uwoc_mj.optics._receivers: receivers.c's lens and quadrant responses,
  built by the package's own build (setup.py, `pip install .` or `python setup.py build_ext
  --inplace`). Every argument is a float (METH_FASTCALL: a call costs about what a Python
  function call does); ``sample`` stores the quadrant's sunflower points once.
  uwoc_mj/optics/receivers_native.py is the Python side.
*/
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>
#include "../py_buffer.h"
#include "../py_math.h"

int uwoc_receivers_layout(void);
double uwoc_disc_overlap(double offset, double a, double r);
void uwoc_quadrant_split(double a, double r, double cx, double cy, double offset, int n,
                         const double* unit, double* d_pan, double* d_tilt);
double uwoc_lens_cut(double f, double a, double r, double aligned, double theta_deg);
double uwoc_qpd_cut(double f, double a, double r, int n, const double* unit, double e_rad);
double uwoc_lens_cut_slope(double f, double a, double r, double aligned, double h,
                           double theta_deg);
double uwoc_qpd_cut_slope(double f, double a, double r, int n, const double* unit, double h,
                          double e_rad);

#define MAX_POINTS 8192
static double unit[2 * MAX_POINTS];
static int n_points = 0;

/* nargs floats (or ints) into out; 0 with a TypeError otherwise. */
static int floats(PyObject* const* args, Py_ssize_t nargs, Py_ssize_t expected,
                  const char* name, double* out) {
  if (nargs != expected) {
    PyErr_Format(PyExc_TypeError, "_receivers.%s: expected %zd floats, got %zd", name,
                 expected, nargs);
    return 0;
  }
  for (Py_ssize_t i = 0; i < nargs; i++) {
    out[i] = PyFloat_Check(args[i]) ? PyFloat_AS_DOUBLE(args[i]) : PyFloat_AsDouble(args[i]);
    if (out[i] == -1.0 && PyErr_Occurred()) return 0;
  }
  return 1;
}

static int sampled(void) {
  if (n_points > 0) return 1;
  PyErr_SetString(PyExc_RuntimeError, "_receivers: no sample points (call sample first)");
  return 0;
}

static PyObject* sample(PyObject* self, PyObject* arg) {
  Py_buffer v;
  const int got = uwoc_float64(arg, &v, 0);
  if (got == 0) return NULL;
  const Py_ssize_t n = got > 0 ? v.len / (Py_ssize_t)(2 * sizeof(double)) : 0;
  if (n < 1 || n > MAX_POINTS || v.len != n * (Py_ssize_t)(2 * sizeof(double))) {
    if (got > 0) PyBuffer_Release(&v);
    PyErr_Format(PyExc_ValueError, "_receivers.sample: expected (n, 2) float64, n <= %d",
                 MAX_POINTS);
    return NULL;
  }
  memcpy(unit, v.buf, (size_t)v.len);
  n_points = (int)n;
  PyBuffer_Release(&v);
  Py_RETURN_NONE;
}

/* quadrant(a, r, vz, cx, cy, offset) -> (rho, d_pan, d_tilt) */
static PyObject* quadrant(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  double x[6], d_pan, d_tilt;
  if (!floats(args, nargs, 6, "quadrant", x) || !sampled()) return NULL;
  const double rho = x[2] * uwoc_disc_overlap(x[5], x[0], x[1]);
  if (rho <= 0.0) return Py_BuildValue("(ddd)", rho, Py_NAN, Py_NAN);
  uwoc_quadrant_split(x[0], x[1], x[3], x[4], x[5], n_points, unit, &d_pan, &d_tilt);
  return Py_BuildValue("(ddd)", rho, d_pan, d_tilt);
}

static PyObject* overlap(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  double x[3];
  if (!floats(args, nargs, 3, "overlap", x)) return NULL;
  return PyFloat_FromDouble(uwoc_disc_overlap(x[0], x[1], x[2]));
}

static PyObject* lens_cut(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  double x[5];
  if (!floats(args, nargs, 5, "lens_cut", x)) return NULL;
  return PyFloat_FromDouble(uwoc_lens_cut(x[0], x[1], x[2], x[3], x[4]));
}

static PyObject* lens_cut_slope(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  double x[6];
  if (!floats(args, nargs, 6, "lens_cut_slope", x)) return NULL;
  return PyFloat_FromDouble(uwoc_lens_cut_slope(x[0], x[1], x[2], x[3], x[4], x[5]));
}

static PyObject* qpd_cut(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  double x[4];
  if (!floats(args, nargs, 4, "qpd_cut", x) || !sampled()) return NULL;
  return PyFloat_FromDouble(uwoc_qpd_cut(x[0], x[1], x[2], n_points, unit, x[3]));
}

static PyObject* qpd_cut_slope(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  double x[5];
  if (!floats(args, nargs, 5, "qpd_cut_slope", x) || !sampled()) return NULL;
  return PyFloat_FromDouble(uwoc_qpd_cut_slope(x[0], x[1], x[2], n_points, unit, x[3], x[4]));
}

static PyObject* py_hypot = NULL;  /* math.hypot: CPython's own, not the C library's */

/* quadrant_respond(f, a, r, vx, vy, vz) -> (rho, qpd_pan, qpd_tilt, (four shares)): a
   quadrant receiver's respond (receivers.py's QuadrantDetector._respond_python, its
   operations in their order): the spot's centre (-f vx / vz, -f vy / vz), its offset by
   math.hypot, rho and the halves' differences (quadrant), the shares by the product rule;
   (0, nan, nan, zeros) behind the lens or off the detector. */
static PyObject* quadrant_respond(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  double x[6], d_pan, d_tilt, offset;
  if (!floats(args, nargs, 6, "quadrant_respond", x) || !sampled()) return NULL;
  const double f = x[0], a = x[1], r = x[2], vx = x[3], vy = x[4], vz = x[5];
  if (vz <= 0.0) return Py_BuildValue("(ddd(dddd))", 0.0, Py_NAN, Py_NAN, 0.0, 0.0, 0.0, 0.0);
  const double cx = -f * vx / vz, cy = -f * vy / vz;
  if (!py_call_hypot(py_hypot, cx, cy, &offset)) return NULL;
  const double rho = vz * uwoc_disc_overlap(offset, a, r);
  if (rho <= 0.0) {
    return Py_BuildValue("(ddd(dddd))", 0.0, Py_NAN, Py_NAN, 0.0, 0.0, 0.0, 0.0);
  }
  uwoc_quadrant_split(a, r, cx, cy, offset, n_points, unit, &d_pan, &d_tilt);
  const double yp = (1.0 + d_pan) / 2.0, xm = (1.0 + d_tilt) / 2.0;
  const double ym = 1.0 - yp, xp = 1.0 - xm;
  return Py_BuildValue("(ddd(dddd))", rho, d_pan, d_tilt, rho * (yp * xm), rho * (yp * xp),
                       rho * (ym * xp), rho * (ym * xm));
}

static PyMethodDef methods[] = {
  {"quadrant_respond", (PyCFunction)(void (*)(void))quadrant_respond, METH_FASTCALL,
   "A quadrant receiver's rho, differences and shares for a direction (receivers.py)."},
  {"sample", sample, METH_O, "Store the quadrant's (n, 2) sample points of the unit disc."},
  {"overlap", (PyCFunction)(void (*)(void))overlap, METH_FASTCALL,
   "overlap(offset, a, r): the spot's fraction on the detector (receivers.c)."},
  {"quadrant", (PyCFunction)(void (*)(void))quadrant, METH_FASTCALL,
   "quadrant(a, r, vz, cx, cy, offset) -> (rho, d_pan, d_tilt) (receivers.c)."},
  {"lens_cut", (PyCFunction)(void (*)(void))lens_cut, METH_FASTCALL,
   "lens_cut(f, a, r, aligned, theta_deg): rho / rho(0) off axis (receivers.c)."},
  {"lens_cut_slope", (PyCFunction)(void (*)(void))lens_cut_slope, METH_FASTCALL,
   "lens_cut_slope(f, a, r, aligned, h_deg, theta_deg): its central difference."},
  {"qpd_cut", (PyCFunction)(void (*)(void))qpd_cut, METH_FASTCALL,
   "qpd_cut(f, a, r, e_rad): qpd_pan at a pan error (receivers.c)."},
  {"qpd_cut_slope", (PyCFunction)(void (*)(void))qpd_cut_slope, METH_FASTCALL,
   "qpd_cut_slope(f, a, r, h_rad, e_rad): its central difference."},
  {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
  PyModuleDef_HEAD_INIT, "_receivers",
  "The lens and quadrant receivers' responses (uwoc_mj/optics/receivers.c).", -1, methods,
};

PyMODINIT_FUNC PyInit__receivers(void) {
  py_hypot = py_math_hypot();
  if (py_hypot == NULL) return NULL;
  PyObject* mod = PyModule_Create(&module);
  if (mod == NULL) return NULL;
  if (PyModule_AddIntConstant(mod, "layout", uwoc_receivers_layout()) < 0) {
    Py_DECREF(mod);
    return NULL;
  }
  return mod;
}
