/*
  The Python module uwoc_mj.tracking._belief: belief.c's grid arithmetic, built by the
  package's own build (setup.py, `pip install .` or `python setup.py build_ext --inplace`).

  Four functions, `update`, `moments`, `qpd_terms` and `in_view`, take the arrays as C-contiguous
  float64 buffers (numpy arrays; a buffer of the wrong size is a ValueError) and call
  belief.c's (which documents the arguments); `turn_sums` takes Python lists of floats (the
  light evidence's last turn, kept as lists) and returns a tuple; `interpolation` and
  `kernel` write the re-zoom's and the diffusion's matrices, `view_cosines` the in-view
  table's cosines; `ndtr` (a buffer) and `ndtri` (a float) the normal CDF and its inverse the
  update sums, for the tests.
  uwoc_mj/tracking/belief_native.py is the Python side. `layout` is belief.c's argument
  layout.
*/
#define PY_SSIZE_T_CLEAN
#include <Python.h>

void uwoc_belief_update(int n_axes, int n, const double* log_table, long table_n,
                        double per_theta, double base0, double base1, const double* hu0,
                        const double* hu1, const double* w, double* l, double* post,
                        double* log_g, int dark, int init_l, double log_v, double s,
                        double inv_sd, const double* q_theta, const double* q_values,
                        long q_n, double qpd0, double qpd1, double var_q, double* lq,
                        double outlier, double k, int predictive, double inv_sd0,
                        double* z_pred, double* out);
double uwoc_belief_ndtr(double a);
double uwoc_belief_ndtri(double y0);
void uwoc_belief_moments(int n_axes, int n, const double* w, const double* hu0,
                         const double* hu1, const double* log_g, double* out);
void uwoc_belief_qpd_terms(int n, double base, const double* hu, const double* theta,
                           const double* values, long table_n, double qpd, double var_q,
                           double* out);
void uwoc_belief_in_view(int n_axes, int n, const double* w, const double* hu0,
                         const double* hu1, double a0, double a1, double b0, double b1,
                         const double* table, long table_n, double per2, double* out);
void uwoc_belief_turn_sums(int n, const double* j, const double* l, const double* p,
                           const double* q, double* out);
void uwoc_belief_interpolation(int n_new, const double* new_nodes, int n_old, double old0,
                               double old1, double* m);
void uwoc_belief_kernel(int n, const double* e, double* k);
void uwoc_belief_view_cosines(int n_axes, int n, double big_r, double a, double* out);
int uwoc_belief_layout(void);

/* Each buffer holds at least `need` doubles. */
static int check(Py_buffer* views, const Py_ssize_t* need, int count) {
  for (int i = 0; i < count; i++) {
    if (views[i].len < need[i] * (Py_ssize_t)sizeof(double)) {
      PyErr_Format(PyExc_ValueError, "_belief: buffer %d holds %zd bytes, needs %zd doubles",
                   i, views[i].len, need[i]);
      return 0;
    }
  }
  return 1;
}

static void release(Py_buffer* views, int count) {
  for (int i = 0; i < count; i++) PyBuffer_Release(&views[i]);
}

static PyObject* update(PyObject* self, PyObject* args) {
  int n_axes, n, dark, init_l, has_qpd, predictive;
  double per_theta, base0, base1, log_v, s, inv_sd, qpd0, qpd1, var_q, outlier, k, inv_sd0;
  Py_buffer v[12];
  memset(v, 0, sizeof(v));
  if (!PyArg_ParseTuple(args, "iiy*dddy*y*y*w*w*w*iidddiy*y*dddw*ddidw*w*", &n_axes, &n,
                        &v[0], &per_theta, &base0, &base1, &v[1], &v[2], &v[3], &v[4], &v[5],
                        &v[6], &dark, &init_l, &log_v, &s, &inv_sd, &has_qpd, &v[7], &v[8],
                        &qpd0, &qpd1, &var_q, &v[9], &outlier, &k, &predictive, &inv_sd0,
                        &v[11], &v[10])) {
    release(v, 12);
    return NULL;
  }
  const Py_ssize_t size = n_axes == 1 ? n : (Py_ssize_t)n * n;
  const Py_ssize_t n1 = n_axes == 1 ? 1 : n;
  const Py_ssize_t q_n = v[7].len / (Py_ssize_t)sizeof(double);
  const Py_ssize_t need[12] = {1, n, n1, size, size, size, size, has_qpd ? 2 : 0,
                               has_qpd ? q_n : 0, has_qpd ? (Py_ssize_t)n * n_axes : 0, 10,
                               predictive ? size : 0};
  if ((n_axes != 1 && n_axes != 2) || n < 2 || (has_qpd && q_n < 2) || !check(v, need, 12)) {
    if (!PyErr_Occurred())
      PyErr_SetString(PyExc_ValueError, "_belief: n_axes 1 or 2, n >= 2, table >= 2");
    release(v, 12);
    return NULL;
  }
  uwoc_belief_update(n_axes, n, v[0].buf, (long)(v[0].len / sizeof(double)), per_theta, base0,
                     base1, v[1].buf, v[2].buf, v[3].buf, v[4].buf, v[5].buf, v[6].buf, dark,
                     init_l, log_v, s, inv_sd, has_qpd ? v[7].buf : NULL,
                     has_qpd ? v[8].buf : NULL, (long)q_n, qpd0, qpd1, var_q,
                     has_qpd ? v[9].buf : NULL, outlier, k, predictive, inv_sd0,
                     predictive ? v[11].buf : NULL, v[10].buf);
  release(v, 12);
  Py_RETURN_NONE;
}

static PyObject* moments(PyObject* self, PyObject* args) {
  int n_axes, n, has_log_g;
  Py_buffer v[5];
  memset(v, 0, sizeof(v));
  if (!PyArg_ParseTuple(args, "iiy*y*y*iy*w*", &n_axes, &n, &v[0], &v[1], &v[2], &has_log_g,
                        &v[3], &v[4])) {
    release(v, 5);
    return NULL;
  }
  const Py_ssize_t size = n_axes == 1 ? n : (Py_ssize_t)n * n;
  const Py_ssize_t need[5] = {size, n, n_axes == 1 ? 0 : n, has_log_g ? size : 0, 5};
  if ((n_axes != 1 && n_axes != 2) || n < 2 || !check(v, need, 5)) {
    if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "_belief: n_axes 1 or 2, n >= 2");
    release(v, 5);
    return NULL;
  }
  uwoc_belief_moments(n_axes, n, v[0].buf, v[1].buf, v[2].buf, has_log_g ? v[3].buf : NULL,
                      v[4].buf);
  release(v, 5);
  Py_RETURN_NONE;
}

static PyObject* qpd_terms(PyObject* self, PyObject* args) {
  int n;
  double base, qpd, var_q;
  Py_buffer v[4];
  memset(v, 0, sizeof(v));
  if (!PyArg_ParseTuple(args, "idy*y*y*ddw*", &n, &base, &v[0], &v[1], &v[2], &qpd, &var_q,
                        &v[3])) {
    release(v, 4);
    return NULL;
  }
  const Py_ssize_t table_n = v[1].len / (Py_ssize_t)sizeof(double);
  const Py_ssize_t need[4] = {n, 2, table_n, n};
  if (n < 1 || table_n < 2 || !check(v, need, 4)) {
    if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "_belief: n >= 1, table >= 2");
    release(v, 4);
    return NULL;
  }
  uwoc_belief_qpd_terms(n, base, v[0].buf, v[1].buf, v[2].buf, (long)table_n, qpd, var_q,
                        v[3].buf);
  release(v, 4);
  Py_RETURN_NONE;
}

static PyObject* in_view(PyObject* self, PyObject* args) {
  int n_axes, n;
  double a0, a1, b0, b1, per2;
  Py_buffer v[5];
  memset(v, 0, sizeof(v));
  if (!PyArg_ParseTuple(args, "iiy*y*y*ddddy*dw*", &n_axes, &n, &v[0], &v[1], &v[2], &a0,
                        &a1, &b0, &b1, &v[3], &per2, &v[4])) {
    release(v, 5);
    return NULL;
  }
  const Py_ssize_t size = n_axes == 1 ? n : (Py_ssize_t)n * n;
  const Py_ssize_t table_n = v[3].len / (Py_ssize_t)sizeof(double);
  const Py_ssize_t need[5] = {size, n, n_axes == 1 ? 0 : n, 1, 2};
  if ((n_axes != 1 && n_axes != 2) || n < 2 || table_n < 1 || !check(v, need, 5)) {
    if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "_belief: n_axes 1 or 2, n >= 2");
    release(v, 5);
    return NULL;
  }
  uwoc_belief_in_view(n_axes, n, v[0].buf, v[1].buf, v[2].buf, a0, a1, b0, b1, v[3].buf,
                      (long)table_n, per2, v[4].buf);
  release(v, 5);
  Py_RETURN_NONE;
}

static PyObject* interpolation(PyObject* self, PyObject* args) {
  double old0, old1;
  int n_old;
  Py_buffer v[2];
  memset(v, 0, sizeof(v));
  if (!PyArg_ParseTuple(args, "y*iddw*", &v[0], &n_old, &old0, &old1, &v[1])) {
    release(v, 2);
    return NULL;
  }
  const Py_ssize_t n_new = v[0].len / (Py_ssize_t)sizeof(double);
  const Py_ssize_t need[2] = {n_new, n_new * n_old};
  if (n_old < 2 || n_new < 1 || !check(v, need, 2)) {
    if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "_belief: n_old >= 2, n_new >= 1");
    release(v, 2);
    return NULL;
  }
  uwoc_belief_interpolation((int)n_new, v[0].buf, n_old, old0, old1, v[1].buf);
  release(v, 2);
  Py_RETURN_NONE;
}

/* (in, out): a readable and a writable buffer into v[0], v[1]; 0 (released, an exception
   set) if the arguments are not two such. */
static int in_out(PyObject* args, Py_buffer* v) {
  memset(v, 0, 2 * sizeof(Py_buffer));
  if (PyArg_ParseTuple(args, "y*w*", &v[0], &v[1])) return 1;
  release(v, 2);
  return 0;
}

static PyObject* kernel(PyObject* self, PyObject* args) {
  Py_buffer v[2];
  if (!in_out(args, v)) return NULL;
  const Py_ssize_t n = v[0].len / (Py_ssize_t)sizeof(double);
  const Py_ssize_t need[2] = {n, n * n};
  if (n < 1 || n > 4096 || !check(v, need, 2)) {
    if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "_belief: 1 to 4096 distances");
    release(v, 2);
    return NULL;
  }
  uwoc_belief_kernel((int)n, v[0].buf, v[1].buf);
  release(v, 2);
  Py_RETURN_NONE;
}

static PyObject* view_cosines(PyObject* self, PyObject* args) {
  int n_axes, n;
  double big_r, a;
  Py_buffer v[1];
  memset(v, 0, sizeof(v));
  if (!PyArg_ParseTuple(args, "iiddw*", &n_axes, &n, &big_r, &a, &v[0])) {
    release(v, 1);
    return NULL;
  }
  const Py_ssize_t need[1] = {(Py_ssize_t)n * (n_axes == 1 ? 2 : 1)};
  if ((n_axes != 1 && n_axes != 2) || n < 2 || !(a > 0.0) || !check(v, need, 1)) {
    if (!PyErr_Occurred())
      PyErr_SetString(PyExc_ValueError, "_belief: n_axes 1 or 2, n >= 2, a > 0");
    release(v, 1);
    return NULL;
  }
  uwoc_belief_view_cosines(n_axes, n, big_r, a, v[0].buf);
  release(v, 1);
  Py_RETURN_NONE;
}

/* ndtr(x, out): belief.c's uwoc_belief_ndtr (scipy.special.ndtr's arithmetic) over a buffer
   of doubles, into out (at least as long). */
static PyObject* ndtr(PyObject* self, PyObject* args) {
  Py_buffer v[2];
  if (!in_out(args, v)) return NULL;
  const Py_ssize_t n = v[0].len / (Py_ssize_t)sizeof(double);
  const Py_ssize_t need[2] = {n, n};
  if (!check(v, need, 2)) {
    release(v, 2);
    return NULL;
  }
  const double* x = v[0].buf;
  double* out = v[1].buf;
  for (Py_ssize_t i = 0; i < n; i++) out[i] = uwoc_belief_ndtr(x[i]);
  release(v, 2);
  Py_RETURN_NONE;
}

/* ndtri(y): belief.c's uwoc_belief_ndtri (scipy.special.ndtri's arithmetic) of a float. */
static PyObject* ndtri(PyObject* self, PyObject* arg) {
  const double y = PyFloat_AsDouble(arg);
  if (y == -1.0 && PyErr_Occurred()) return NULL;
  return PyFloat_FromDouble(uwoc_belief_ndtri(y));
}

/* A list of n floats into out; 0 (an exception set) if it is not one. */
static int floats(PyObject* list, Py_ssize_t n, double* out) {
  if (!PyList_Check(list) || PyList_GET_SIZE(list) != n) {
    PyErr_Format(PyExc_ValueError, "_belief.turn_sums: lists of %zd floats expected", n);
    return 0;
  }
  for (Py_ssize_t k = 0; k < n; k++) {
    PyObject* item = PyList_GET_ITEM(list, k);
    out[k] = PyFloat_CheckExact(item) ? PyFloat_AS_DOUBLE(item) : PyFloat_AsDouble(item);
    if (out[k] == -1.0 && PyErr_Occurred()) return 0;
  }
  return 1;
}

/* turn_sums(j, l, p[, q]): belief.c's uwoc_belief_turn_sums on lists of floats (q: two
   axes), its twelve sums as a tuple. */
static PyObject* turn_sums(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 3 && nargs != 4) {
    PyErr_SetString(PyExc_TypeError, "_belief.turn_sums: (j, l, p) or (j, l, p, q)");
    return NULL;
  }
  if (!PyList_Check(args[0])) {
    PyErr_SetString(PyExc_ValueError, "_belief.turn_sums: j must be a list");
    return NULL;
  }
  const Py_ssize_t n = PyList_GET_SIZE(args[0]);
  if (n < 1 || n > 4096) {
    PyErr_SetString(PyExc_ValueError, "_belief.turn_sums: 1 to 4096 samples");
    return NULL;
  }
  double buf[4 * n], out[12];
  double* q = nargs == 4 ? buf + 3 * n : NULL;
  for (Py_ssize_t a = 0; a < nargs; a++)
    if (!floats(args[a], n, buf + a * n)) return NULL;
  uwoc_belief_turn_sums((int)n, buf, buf + n, buf + 2 * n, q, out);
  PyObject* result = PyTuple_New(12);
  if (result == NULL) return NULL;
  for (int k = 0; k < 12; k++) {
    PyObject* value = PyFloat_FromDouble(out[k]);
    if (value == NULL) {
      Py_DECREF(result);
      return NULL;
    }
    PyTuple_SET_ITEM(result, k, value);
  }
  return result;
}

static PyMethodDef methods[] = {
  {"ndtr", ndtr, METH_VARARGS,
   "The standard normal CDF over a buffer, scipy's arithmetic (belief.c: uwoc_belief_ndtr)."},
  {"ndtri", ndtri, METH_O,
   "The standard normal CDF's inverse, scipy's arithmetic (belief.c: uwoc_belief_ndtri)."},
  {"view_cosines", view_cosines, METH_VARARGS,
   "The in-view table's cosines (belief.c: uwoc_belief_view_cosines)."},
  {"interpolation", interpolation, METH_VARARGS,
   "The re-zoom's interpolation matrix (belief.c: uwoc_belief_interpolation)."},
  {"kernel", kernel, METH_VARARGS,
   "The diffusion's kernel (belief.c: uwoc_belief_kernel)."},
  {"turn_sums", (PyCFunction)(void (*)(void))turn_sums, METH_FASTCALL,
   "The light evidence's sums over a turn (belief.c: uwoc_belief_turn_sums)."},
  {"update", update, METH_VARARGS, "One sample's grid update (belief.c: uwoc_belief_update)."},
  {"moments", moments, METH_VARARGS, "The weights' moments (belief.c: uwoc_belief_moments)."},
  {"qpd_terms", qpd_terms, METH_VARARGS,
   "A quadrant difference's term per node (belief.c: uwoc_belief_qpd_terms)."},
  {"in_view", in_view, METH_VARARGS,
   "The expected in-view fraction at two positions (belief.c: uwoc_belief_in_view)."},
  {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
  PyModuleDef_HEAD_INIT, "_belief",
  "The belief tracker's grid arithmetic (uwoc_mj/tracking/belief.c).", -1, methods,
};

PyMODINIT_FUNC PyInit__belief(void) {
  PyObject* m = PyModule_Create(&module);
  if (m == NULL) return NULL;
  if (PyModule_AddIntConstant(m, "layout", uwoc_belief_layout()) < 0) {
    Py_DECREF(m);
    return NULL;
  }
  return m;
}
