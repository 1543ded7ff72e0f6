/*
  The Python module uwoc_mj.tracking._belief: belief.c's grid arithmetic, built by the
  package's own build (setup.py, `pip install .` or `python setup.py build_ext --inplace`).

  Four functions, `update`, `moments`, `qpd_terms` and `in_view`, take the arrays as C-contiguous
  float64 buffers (numpy arrays; a buffer of the wrong size is a ValueError) and call
  belief.c's (which documents the arguments); uwoc_mj/tracking/belief_native.py is the
  Python side. `layout` is belief.c's argument layout.
*/
#define PY_SSIZE_T_CLEAN
#include <Python.h>

void uwoc_belief_update(int n_axes, int n, const double* log_table, long table_n,
                        double per_theta, double base0, double base1, const double* hu0,
                        const double* hu1, const double* w, double* l, double* post,
                        double* log_g, int dark, int init_l, double log_v, double s,
                        double inv_sd, const double* q_theta, const double* q_values,
                        long q_n, double qpd0, double qpd1, double var_q, double* lq,
                        double outlier, double k, double* out);
void uwoc_belief_moments(int n_axes, int n, const double* w, const double* hu0,
                         const double* hu1, const double* log_g, double* out);
void uwoc_belief_qpd_terms(int n, double base, const double* hu, const double* theta,
                           const double* values, long table_n, double qpd, double var_q,
                           double* out);
void uwoc_belief_in_view(int n_axes, int n, const double* w, const double* hu0,
                         const double* hu1, double a0, double a1, double b0, double b1,
                         const double* table, long table_n, double per2, double* out);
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
  int n_axes, n, dark, init_l, has_qpd;
  double per_theta, base0, base1, log_v, s, inv_sd, qpd0, qpd1, var_q, outlier, k;
  Py_buffer v[11];
  memset(v, 0, sizeof(v));
  if (!PyArg_ParseTuple(args, "iiy*dddy*y*y*w*w*w*iidddiy*y*dddw*ddw*", &n_axes, &n, &v[0],
                        &per_theta, &base0, &base1, &v[1], &v[2], &v[3], &v[4], &v[5],
                        &v[6], &dark, &init_l, &log_v, &s, &inv_sd, &has_qpd, &v[7], &v[8],
                        &qpd0, &qpd1, &var_q, &v[9], &outlier, &k, &v[10])) {
    release(v, 11);
    return NULL;
  }
  const Py_ssize_t size = n_axes == 1 ? n : (Py_ssize_t)n * n;
  const Py_ssize_t n1 = n_axes == 1 ? 1 : n;
  const Py_ssize_t q_n = v[7].len / (Py_ssize_t)sizeof(double);
  const Py_ssize_t need[11] = {1, n, n1, size, size, size, size, has_qpd ? 2 : 0,
                               has_qpd ? q_n : 0, has_qpd ? (Py_ssize_t)n * n_axes : 0, 8};
  if ((n_axes != 1 && n_axes != 2) || n < 2 || (has_qpd && q_n < 2) || !check(v, need, 11)) {
    if (!PyErr_Occurred())
      PyErr_SetString(PyExc_ValueError, "_belief: n_axes 1 or 2, n >= 2, table >= 2");
    release(v, 11);
    return NULL;
  }
  uwoc_belief_update(n_axes, n, v[0].buf, (long)(v[0].len / sizeof(double)), per_theta, base0,
                     base1, v[1].buf, v[2].buf, v[3].buf, v[4].buf, v[5].buf, v[6].buf, dark,
                     init_l, log_v, s, inv_sd, has_qpd ? v[7].buf : NULL,
                     has_qpd ? v[8].buf : NULL, (long)q_n, qpd0, qpd1, var_q,
                     has_qpd ? v[9].buf : NULL, outlier, k, v[10].buf);
  release(v, 11);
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

static PyMethodDef methods[] = {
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
