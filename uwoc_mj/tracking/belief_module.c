/*
  The Python module uwoc_mj.tracking._belief: belief.c's grid arithmetic, built by the
  package's own build (setup.py, `pip install .` or `python setup.py build_ext --inplace`).

  Four functions, `update`, `moments`, `qpd_terms` and `in_view`, take the arrays as C-contiguous
  float64 buffers (numpy arrays; a buffer of the wrong size is a ValueError) and call
  belief.c's (which documents the arguments); `turn_sums` takes Python lists of floats (the
  light evidence's last turn, kept as lists) and returns a tuple; `interpolation` and
  `kernel` write the re-zoom's and the diffusion's matrices, `diffuse` applies the latter,
  `widen_table` the likelihood's widening per response-table entry for a grid cell,
  `resample` the re-zoom's products of the weights and gains, `table_interp` numpy.interp
  on a response table (the supervisor's first-light fit), `moving_scores` the moving
  first-light fit's scores over its grid,
  `view_cosines` the in-view table's cosines; `ndtr` (a buffer) and `ndtri` (a float) the normal CDF and its inverse the
  update sums, and `vector` whether belief.c's vector kernels run (off and on), for the
  tests. `advance`, `take_moments`, `finish`, `gate`, `fading`,
  `export`, `process_scale`, `window` and `posterior` are the period's scalar state, written here on the
  Python objects (below, before the method table).
  uwoc_mj/tracking/belief_native.py is the Python side. `layout` is belief.c's argument
  layout.
*/
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <string.h>

#include "../py_math.h"
#include "belief.h"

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

/* args[at] as a C int into *out; 0 (an exception set) if it is not one. */
static int arg_i(PyObject* const* args, int at, int* out) {
  const long x = PyLong_AsLong(args[at]);
  if (x == -1 && PyErr_Occurred()) return 0;
  if (x < INT_MIN || x > INT_MAX) {
    PyErr_SetString(PyExc_OverflowError, "_belief: an int argument out of range");
    return 0;
  }
  *out = (int)x;
  return 1;
}

/* args[at] as a double into *out; 0 (an exception set) if it is not one. */
static int arg_d(PyObject* const* args, int at, double* out) {
  PyObject* x = args[at];
  *out = PyFloat_CheckExact(x) ? PyFloat_AS_DOUBLE(x) : PyFloat_AsDouble(x);
  return !(*out == -1.0 && PyErr_Occurred());
}

/* args[at]'s C-contiguous buffer into *view (writable: as the "w*" format, else "y*"); 0
   (an exception set, view left empty) if it has none. */
static int arg_buffer(PyObject* const* args, int at, Py_buffer* view, int writable) {
  if (PyObject_GetBuffer(args[at], view, writable ? PyBUF_WRITABLE : PyBUF_SIMPLE) < 0)
    return 0;
  if (!PyBuffer_IsContiguous(view, 'C')) {
    PyBuffer_Release(view);
    PyErr_SetString(PyExc_ValueError, "_belief: a C-contiguous buffer expected");
    return 0;
  }
  return 1;
}

/* update(n_axes, n, log_table, per_theta, base0, base1, hu0, hu1, w, l, post, log_g, dark,
   init_l, log_v, s, has_qpd, q_theta, q_values, qpd0, qpd1, var_q, lq, outlier, p_l,
   predictive, inv_sd0, z_pred, out, widen_table, widen): belief.c's uwoc_belief_update (its
   arguments, the tables' lengths from their buffers; q_theta, q_values and lq taken only
   with has_qpd, z_pred only with predictive). Each period's call: its arguments taken one
   by one (no argument tuple, no format string), or as update(fixed, base0, base1, w, post,
   dark, init_l, log_v, s, has_qpd, qpd0, qpd1, var_q, p_l, predictive, inv_sd0) with the
   sixteen that stay while the grid does in a tuple, fixed = (n_axes, n, log_table,
   per_theta, hu0, hu1, l, log_g, q_theta, q_values, lq, outlier, z_pred, out, widen_table,
   widen); that and centre, cell_var, pending: posterior's (mean, var) of the sums written
   (BeliefTracker._moments in the same call); and rates, prior_mean, prior_var as well:
   take_moments of the prior's and that (mean, var) too. */
static PyObject* update_of(PyObject* const* args);

/* The full argument list's positions of the fixed tuple's items and of the other fifteen. */
static const int fixed_at[16] = {0, 1, 2, 3, 6, 7, 9, 11, 17, 18, 22, 23, 27, 28, 29, 30};
static const int moving_at[15] = {4, 5, 8, 10, 12, 13, 14, 15, 16, 19, 20, 21, 24, 25, 26};

static PyObject* posterior(PyObject* self, PyObject* const* args, Py_ssize_t nargs);
static PyObject* take_moments(PyObject* self, PyObject* const* args, Py_ssize_t nargs);

static PyObject* update(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs == 31) return update_of(args);
  if ((nargs != 16 && nargs != 19 && nargs != 22) || !PyTuple_Check(args[0])
      || PyTuple_GET_SIZE(args[0]) != 16) {
    PyErr_SetString(PyExc_TypeError, "_belief.update: 31 arguments, or a tuple of 16 and 15 "
                    "[and centre, cell_var, pending[, rates, prior_mean, prior_var]] "
                    "(belief.c)");
    return NULL;
  }
  PyObject* all[31];
  for (int i = 0; i < 16; i++) all[fixed_at[i]] = PyTuple_GET_ITEM(args[0], i);
  for (int i = 0; i < 15; i++) all[moving_at[i]] = args[1 + i];
  PyObject* done = update_of(all);
  if (done == NULL || nargs == 16) return done;
  Py_DECREF(done);
  PyObject* const sums[4] = {all[28], args[16], args[17], args[18]};
  PyObject* moments = posterior(self, sums, 4);
  if (moments == NULL || nargs == 19) return moments;
  PyObject* const taken[5] = {args[19], args[20], args[21], PyTuple_GET_ITEM(moments, 0),
                              PyTuple_GET_ITEM(moments, 1)};
  PyObject* rates_done = take_moments(self, taken, 5);
  if (rates_done == NULL) {
    Py_DECREF(moments);
    return NULL;
  }
  Py_DECREF(rates_done);
  return moments;
}

static PyObject* update_of(PyObject* const* args) {
  int n_axes, n, dark, init_l, has_qpd, predictive;
  double per_theta, base0, base1, log_v, s, qpd0, qpd1, var_q, outlier, p_l, inv_sd0;
  if (!arg_i(args, 0, &n_axes) || !arg_i(args, 1, &n) || !arg_d(args, 3, &per_theta)
      || !arg_d(args, 4, &base0) || !arg_d(args, 5, &base1) || !arg_i(args, 12, &dark)
      || !arg_i(args, 13, &init_l) || !arg_d(args, 14, &log_v) || !arg_d(args, 15, &s)
      || !arg_i(args, 16, &has_qpd) || !arg_d(args, 19, &qpd0) || !arg_d(args, 20, &qpd1)
      || !arg_d(args, 21, &var_q) || !arg_d(args, 23, &outlier) || !arg_d(args, 24, &p_l)
      || !arg_i(args, 25, &predictive) || !arg_d(args, 26, &inv_sd0))
    return NULL;
  /* v[0 .. 13]: log_table, hu0, hu1, w, l, post, log_g, q_theta, q_values, lq, out, z_pred,
     widen_table, widen (their positions below; writable as the old format's "w*"). */
  static const int at[14] = {2, 6, 7, 8, 9, 10, 11, 17, 18, 22, 28, 27, 29, 30};
  static const int writable[14] = {0, 0, 0, 0, 1, 1, 1, 0, 0, 1, 1, 1, 0, 1};
  Py_buffer v[14];
  memset(v, 0, sizeof(v));
  for (int i = 0; i < 14; i++) {
    if ((i >= 7 && i <= 9 && !has_qpd) || (i == 11 && !predictive)) continue;
    if (!arg_buffer(args, at[i], &v[i], writable[i])) {
      release(v, 14);
      return NULL;
    }
  }
  const Py_ssize_t size = n_axes == 1 ? n : (Py_ssize_t)n * n;
  const Py_ssize_t n1 = n_axes == 1 ? 1 : n;
  const Py_ssize_t q_n = v[7].len / (Py_ssize_t)sizeof(double);
  const Py_ssize_t need[14] = {1, n, n1, size, size, size, size, has_qpd ? 2 : 0,
                               has_qpd ? q_n : 0, has_qpd ? (Py_ssize_t)n * n_axes : 0, 9,
                               predictive ? size : 0, v[0].len / (Py_ssize_t)sizeof(double),
                               size};
  if ((n_axes != 1 && n_axes != 2) || n < 2 || (has_qpd && q_n < 2) || !check(v, need, 14)) {
    if (!PyErr_Occurred())
      PyErr_SetString(PyExc_ValueError, "_belief: n_axes 1 or 2, n >= 2, table >= 2");
    release(v, 14);
    return NULL;
  }
  uwoc_belief_update(n_axes, n, v[0].buf, (long)(v[0].len / sizeof(double)), per_theta, base0,
                     base1, v[1].buf, v[2].buf, v[3].buf, v[4].buf, v[5].buf, v[6].buf, dark,
                     init_l, log_v, s, has_qpd ? v[7].buf : NULL,
                     has_qpd ? v[8].buf : NULL, (long)q_n, qpd0, qpd1, var_q,
                     has_qpd ? v[9].buf : NULL, outlier, p_l, predictive, inv_sd0,
                     predictive ? v[11].buf : NULL, v[10].buf, v[12].buf, v[13].buf);
  release(v, 14);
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

/* diffuse(k0, k1, w, tmp, out[, portable]): belief.c's uwoc_belief_diffuse on n x n buffers
   (n from w's size). */
static PyObject* diffuse(PyObject* self, PyObject* args) {
  Py_buffer v[5];
  int portable = 0;
  memset(v, 0, sizeof(v));
  if (!PyArg_ParseTuple(args, "y*y*y*w*w*|p", &v[0], &v[1], &v[2], &v[3], &v[4], &portable)) {
    release(v, 5);
    return NULL;
  }
  const Py_ssize_t size = v[2].len / (Py_ssize_t)sizeof(double);
  Py_ssize_t n = (Py_ssize_t)sqrt((double)size);
  while (n * n < size) n++;
  const Py_ssize_t need[5] = {size, size, size, size, size};
  if (n < 1 || n * n != size || n > 4096 || !check(v, need, 5)) {
    if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "_belief: n x n weights");
    release(v, 5);
    return NULL;
  }
  uwoc_belief_diffuse((int)n, v[0].buf, v[1].buf, v[2].buf, v[3].buf, v[4].buf, portable);
  release(v, 5);
  Py_RETURN_NONE;
}

/* resample(m0, m1t, w, l, mean_l, tmp, wl, w_out, l_out[, portable]): belief.c's
   uwoc_belief_resample on n x n buffers (n from w's size); returns the total. */
static PyObject* resample(PyObject* self, PyObject* args) {
  Py_buffer v[8];
  double mean_l;
  int portable = 0;
  memset(v, 0, sizeof(v));
  if (!PyArg_ParseTuple(args, "y*y*y*y*dw*w*w*w*|p", &v[0], &v[1], &v[2], &v[3], &mean_l,
                        &v[4], &v[5], &v[6], &v[7], &portable)) {
    release(v, 8);
    return NULL;
  }
  const Py_ssize_t size = v[2].len / (Py_ssize_t)sizeof(double);
  Py_ssize_t n = (Py_ssize_t)sqrt((double)size);
  while (n * n < size) n++;
  const Py_ssize_t need[8] = {size, size, size, size, size, size, size, size};
  if (n < 1 || n * n != size || n > 4096 || !check(v, need, 8)) {
    if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "_belief: n x n weights");
    release(v, 8);
    return NULL;
  }
  const double total = uwoc_belief_resample((int)n, v[0].buf, v[1].buf, v[2].buf, v[3].buf,
                                            mean_l, v[4].buf, v[5].buf, v[6].buf, v[7].buf,
                                            portable);
  release(v, 8);
  return PyFloat_FromDouble(total);
}

/* table_interp(x, xp, fp, right, out): belief.c's uwoc_belief_table_interp over x's
   entries (out as many; xp and fp as many, at least 2). */
static PyObject* table_interp(PyObject* self, PyObject* args) {
  Py_buffer v[4];
  double right;
  memset(v, 0, sizeof(v));
  if (!PyArg_ParseTuple(args, "y*y*y*dw*", &v[0], &v[1], &v[2], &right, &v[3])) {
    release(v, 4);
    return NULL;
  }
  const Py_ssize_t n_x = v[0].len / (Py_ssize_t)sizeof(double);
  const Py_ssize_t n = v[1].len / (Py_ssize_t)sizeof(double);
  const Py_ssize_t need[4] = {n_x, n, n, n_x};
  if (n < 2 || !check(v, need, 4)) {
    if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "_belief: a table of 2 or more");
    release(v, 4);
    return NULL;
  }
  uwoc_belief_table_interp((long)n_x, v[0].buf, (long)n, v[1].buf, v[2].buf, right, v[3].buf);
  release(v, 4);
  Py_RETURN_NONE;
}

/* The int64 buffer v as n indices each in [0, bound): 1, else 0 with ValueError set. */
static int indices(const Py_buffer* v, Py_ssize_t* n, long bound) {
  *n = v->len / (Py_ssize_t)sizeof(int64_t);
  if (*n < 1 || v->len != *n * (Py_ssize_t)sizeof(int64_t)) {
    PyErr_SetString(PyExc_ValueError, "_belief: one or more int64 indices expected");
    return 0;
  }
  const int64_t* index = v->buf;
  for (Py_ssize_t i = 0; i < *n; i++) {
    if (index[i] < 0 || index[i] >= bound) {
      PyErr_SetString(PyExc_ValueError, "_belief: an index outside the table");
      return 0;
    }
  }
  return 1;
}

/* gather_columns(table, rows, index, out): belief.c's uwoc_belief_gather_columns, the
   table's width from its buffer (rows x width doubles), index int64 (n), out rows x n. */
static PyObject* gather_columns(PyObject* self, PyObject* args) {
  Py_buffer v[3];
  long rows;
  memset(v, 0, sizeof(v));
  if (!PyArg_ParseTuple(args, "y*ly*w*", &v[0], &rows, &v[1], &v[2])) {
    release(v, 3);
    return NULL;
  }
  const Py_ssize_t total = v[0].len / (Py_ssize_t)sizeof(double);
  Py_ssize_t n = 0;
  if (rows < 1 || total % rows != 0) {
    PyErr_SetString(PyExc_ValueError, "_belief.gather_columns: a table of whole rows");
  } else if (indices(&v[1], &n, (long)(total / rows))) {
    Py_buffer outs[1] = {v[2]};
    const Py_ssize_t need[1] = {rows * n};
    if (check(outs, need, 1))
      uwoc_belief_gather_columns(rows, (long)(total / rows), v[0].buf, (long)n, v[1].buf,
                                 v[2].buf);
  }
  release(v, 3);
  if (PyErr_Occurred()) return NULL;
  Py_RETURN_NONE;
}

/* row_sums(table, cols, index, sums, head, heads): belief.c's uwoc_belief_row_sums, the
   table's rows from its buffer (rows x cols doubles), index int64 (n), sums cols, heads
   n x head (head <= cols). */
static PyObject* row_sums(PyObject* self, PyObject* args) {
  Py_buffer v[4];
  long cols, head;
  memset(v, 0, sizeof(v));
  if (!PyArg_ParseTuple(args, "y*ly*w*lw*", &v[0], &cols, &v[1], &v[2], &head, &v[3])) {
    release(v, 4);
    return NULL;
  }
  const Py_ssize_t total = v[0].len / (Py_ssize_t)sizeof(double);
  Py_ssize_t n = 0;
  if (cols < 1 || total % cols != 0 || head < 0 || head > cols) {
    PyErr_SetString(PyExc_ValueError, "_belief.row_sums: a table of whole rows, head <= cols");
  } else if (indices(&v[1], &n, (long)(total / cols))) {
    Py_buffer outs[2] = {v[2], v[3]};
    const Py_ssize_t need[2] = {cols, n * head};
    if (check(outs, need, 2))
      uwoc_belief_row_sums(cols, v[0].buf, (long)n, v[1].buf, v[2].buf, head, v[3].buf);
  }
  release(v, 4);
  if (PyErr_Occurred()) return NULL;
  Py_RETURN_NONE;
}

/* widen_table(log_g, h, cap2, out): belief.c's uwoc_belief_widen_table over log_g's entries
   (out as many; 0 <= h < the entries). */
static PyObject* widen_table(PyObject* self, PyObject* args) {
  Py_buffer v[2];
  Py_ssize_t h;
  double cap2;
  memset(v, 0, sizeof(v));
  if (!PyArg_ParseTuple(args, "y*ndw*", &v[0], &h, &cap2, &v[1])) {
    release(v, 2);
    return NULL;
  }
  const Py_ssize_t n = v[0].len / (Py_ssize_t)sizeof(double);
  const Py_ssize_t need[2] = {n, n};
  if (n < 1 || h < 0 || h >= n || !check(v, need, 2)) {
    if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "_belief: 0 <= h < entries");
    release(v, 2);
    return NULL;
  }
  uwoc_belief_widen_table((long)n, v[0].buf, (long)h, cap2, v[1].buf);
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

/* view_table(n_axes, n, big_r, a, scratch, out): belief.c's uwoc_belief_view_table (scratch
   n doubles, 2 n with one axis; out n). */
static PyObject* view_table(PyObject* self, PyObject* args) {
  int n_axes, n;
  double big_r, a;
  Py_buffer v[2];
  memset(v, 0, sizeof(v));
  if (!PyArg_ParseTuple(args, "iiddw*w*", &n_axes, &n, &big_r, &a, &v[0], &v[1])) {
    release(v, 2);
    return NULL;
  }
  const Py_ssize_t need[2] = {(Py_ssize_t)n * (n_axes == 1 ? 2 : 1), (Py_ssize_t)n};
  if ((n_axes != 1 && n_axes != 2) || n < 2 || !(a > 0.0) || !check(v, need, 2)) {
    if (!PyErr_Occurred())
      PyErr_SetString(PyExc_ValueError, "_belief: n_axes 1 or 2, n >= 2, a > 0");
    release(v, 2);
    return NULL;
  }
  uwoc_belief_view_table(n_axes, n, big_r, a, v[0].buf, v[1].buf);
  release(v, 2);
  Py_RETURN_NONE;
}

/* fn(n, x, out) over a buffer x of n doubles, into out (at least as long). */
static PyObject* elementwise(PyObject* args, void (*fn)(long, const double*, double*)) {
  Py_buffer v[2];
  if (!in_out(args, v)) return NULL;
  const Py_ssize_t n = v[0].len / (Py_ssize_t)sizeof(double);
  const Py_ssize_t need[2] = {n, n};
  if (!check(v, need, 2)) {
    release(v, 2);
    return NULL;
  }
  fn((long)n, v[0].buf, v[1].buf);
  release(v, 2);
  Py_RETURN_NONE;
}

/* ndtr(x, out): belief.c's uwoc_belief_ndtr (scipy.special.ndtr's arithmetic) over a buffer
   of doubles, into out (at least as long). */
static PyObject* ndtr(PyObject* self, PyObject* args) {
  return elementwise(args, uwoc_belief_ndtr_into);
}

/* exp(x, out): belief.c's uwoc_belief_exp_into (the vector kernels' exp, the C library's
   bits; the library's exp with them off) over a buffer of doubles, into out. */
static PyObject* exp_into(PyObject* self, PyObject* args) {
  return elementwise(args, uwoc_belief_exp_into);
}

/* exp_replica(): whether the vector kernels' exp is belief.c's replica of the library's
   (its check passed here) rather than the library's own per lane. */
static PyObject* exp_replica(PyObject* self, PyObject* unused) {
  return PyBool_FromLong(uwoc_belief_exp_replica());
}

/* vector(on): belief.c's uwoc_belief_vector (on -1 asks; 0 the scalar code, 1 the vector
   kernels where the processor has them); returns whether the vector kernels run. */
static PyObject* vector(PyObject* self, PyObject* arg) {
  const long on = PyLong_AsLong(arg);
  if (on == -1 && PyErr_Occurred()) return NULL;
  return PyBool_FromLong(uwoc_belief_vector(on < 0 ? -1 : on > 0));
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

/* CPython's math.hypot (the module's init keeps it): turn_fit's least eigenvalue. */
static PyObject* s_hypot;

/* Python's float division by zero. */
static PyObject* zero_division(void) {
  PyErr_SetString(PyExc_ZeroDivisionError, "float division by zero");
  return NULL;
}

/* Python's x ** 2 on a float into *out (CPython's pow, py_square): 1, else 0 with
   OverflowError set where a finite x overflows, as float_pow raises it. */
static int py_pow2(double x, double* out) {
  *out = py_square(x);
  if (isinf(*out) && isfinite(x)) {
    PyErr_SetString(PyExc_OverflowError, "(34, 'Numerical result out of range')");
    return 0;
  }
  return 1;
}

/* turn_fit(j, l, jj, p[, q]): LightEvidence.fit (light_evidence.py) in one call: None while
   l holds fewer samples than j (not a whole turn) or jj <= 0; else belief.c's
   uwoc_belief_turn_sums and the fit's arithmetic on them, Python's float operations in the
   method's order (x ** 2 as CPython's pow, math.hypot as CPython's own): None where the scan
   does not determine h, else (h, s^2 N), h a list of one float per axis. */
static PyObject* turn_fit(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if ((nargs != 4 && nargs != 5) || !PyList_Check(args[0]) || !PyList_Check(args[1])) {
    PyErr_SetString(PyExc_TypeError, "_belief.turn_fit: (j, l, jj, p) or (j, l, jj, p, q)");
    return NULL;
  }
  const Py_ssize_t n = PyList_GET_SIZE(args[0]);
  double jj;
  if (!arg_d(args, 2, &jj)) return NULL;
  if (PyList_GET_SIZE(args[1]) < n || jj <= 0.0) Py_RETURN_NONE;
  if (n < 1 || n > 4096) {
    PyErr_SetString(PyExc_ValueError, "_belief.turn_fit: 1 to 4096 samples");
    return NULL;
  }
  const int two = nargs == 5;
  double buf[4 * n], out[12];
  PyObject* lists[4] = {args[0], args[1], args[3], two ? args[4] : NULL};
  for (int a = 0; a < 3 + two; a++)
    if (!floats(lists[a], n, buf + a * n)) return NULL;
  uwoc_belief_turn_sums((int)n, buf, buf + n, buf + 2 * n, two ? buf + 3 * n : NULL, out);
  const double sp = out[0], sq = out[1], tp = out[2], tq = out[3], spp = out[4];
  const double sqq = out[5], spq = out[6], spl = out[7], sql = out[8], sl = out[9];
  const double tl = out[10], reach = out[11], nf = (double)n;
  const double a11 = spp - sp * sp / nf - tp * tp / jj;
  const double b1 = spl - sp * sl / nf - tp * tl / jj;
  double h0, h1 = 0.0, spread;
  if (!two) {
    if (reach <= 0.0 || a11 <= 1e-12 * reach * reach) Py_RETURN_NONE;
    if (a11 == 0.0) return zero_division();
    h0 = b1 / a11 * reach;
    spread = nf / a11 * reach * reach;
  } else {
    const double a22 = sqq - sq * sq / nf - tq * tq / jj;
    const double a12 = spq - sp * sq / nf - tp * tq / jj;
    const double det = a11 * a22 - a12 * a12;
    double root, trace2;
    if (!py_call_hypot(s_hypot, 0.5 * (a11 - a22), a12, &root)) return NULL;
    const double least = 0.5 * (a11 + a22) - root;
    if (reach <= 0.0) Py_RETURN_NONE;
    if (!py_pow2(a11 + a22, &trace2)) return NULL;
    if (det <= 1e-12 * trace2 || least <= 1e-12 * reach * reach) Py_RETURN_NONE;
    if (det == 0.0 || least == 0.0) return zero_division();
    const double b2 = sql - sq * sl / nf - tq * tl / jj;
    h0 = (a22 * b1 - a12 * b2) / det * reach;
    h1 = (a11 * b2 - a12 * b1) / det * reach;
    spread = nf / least * reach * reach;
  }
  PyObject* h = two ? Py_BuildValue("[dd]", h0, h1) : Py_BuildValue("[d]", h0);
  if (h == NULL) return NULL;
  return Py_BuildValue("Nd", h, spread);
}

/* The per-period scalar state of belief.py's tracker (its rate filters, the lists of its
   moments, the zoom check and the confidence), written with Python's own arithmetic: the
   same operations in the same order as belief.py's reference methods (RateFilter.predict
   and take_moments, _finish), so the same bits (built with -ffp-contract=off). The state
   stays in the Python objects: the filters' attributes and the lists' items are read and
   written here. */

static PyObject *s_b, *s_omega, *s_var_b, *s_cov, *s_var_omega, *s_q_omega;

static int get_d(PyObject* obj, PyObject* name, double* out) {
  PyObject* v = PyObject_GetAttr(obj, name);
  if (v == NULL) return 0;
  *out = PyFloat_AsDouble(v);
  Py_DECREF(v);
  return !(*out == -1.0 && PyErr_Occurred());
}

static int set_d(PyObject* obj, PyObject* name, double x) {
  PyObject* v = PyFloat_FromDouble(x);
  if (v == NULL) return 0;
  const int r = PyObject_SetAttr(obj, name, v);
  Py_DECREF(v);
  return r == 0;
}

/* Item k of a sequence as a double (a list's float read directly). */
static int item_d(PyObject* seq, Py_ssize_t k, double* out) {
  if (PyList_CheckExact(seq) && k < PyList_GET_SIZE(seq)) {
    PyObject* item = PyList_GET_ITEM(seq, k);
    *out = PyFloat_CheckExact(item) ? PyFloat_AS_DOUBLE(item) : PyFloat_AsDouble(item);
  } else {
    PyObject* item = PySequence_GetItem(seq, k);
    if (item == NULL) return 0;
    *out = PyFloat_AsDouble(item);
    Py_DECREF(item);
  }
  return !(*out == -1.0 && PyErr_Occurred());
}

/* list[k] = x (a list of at least k + 1 items). */
static int put_d(PyObject* list, Py_ssize_t k, double x) {
  if (!PyList_Check(list) || k >= PyList_GET_SIZE(list)) {
    PyErr_SetString(PyExc_ValueError, "_belief: a list of one float per axis expected");
    return 0;
  }
  PyObject* v = PyFloat_FromDouble(x);
  if (v == NULL) return 0;
  PyList_SetItem(list, k, v);  /* steals v, releases the old item */
  return 1;
}

/* Python's max(a, b) and min(a, b) of floats: the first unless the second compares
   greater (less), nan included. */
static double py_max(double a, double b) { return b > a ? b : a; }
static double py_min(double a, double b) { return b < a ? b : a; }

/* advance(u, gimbal_rate, lim, q, gimbal, g_next, centre, mean, var, rates): per axis a
   (rates' length), BeliefTracker._advance's loop: the gimbal's angle, the next rate eq. 6
   gives it (clipped to +-lim), RateFilter.predict, the grid's centre and the moments
   carried by the rate, the variance by q. */
static PyObject* advance(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 10 || !PyList_Check(args[9])) {
    PyErr_SetString(PyExc_TypeError, "_belief.advance: (u, gimbal_rate, lim, q, gimbal, "
                    "g_next, centre, mean, var, rates)");
    return NULL;
  }
  const double lim = PyFloat_AsDouble(args[2]), q = PyFloat_AsDouble(args[3]);
  if (PyErr_Occurred()) return NULL;
  PyObject* rates = args[9];
  for (Py_ssize_t a = 0; a < PyList_GET_SIZE(rates); a++) {
    PyObject* f = PyList_GET_ITEM(rates, a);
    double u, g, x, c, d, omega, var_b, q_omega;
    if (!item_d(args[0], a, &u) || !item_d(args[1], a, &g)) return NULL;
    if (!item_d(args[4], a, &x) || !put_d(args[4], a, x + g)) return NULL;
    if (!put_d(args[5], a, py_min(py_max(g + u, -lim), lim))) return NULL;
    if (!get_d(f, s_cov, &c) || !get_d(f, s_var_omega, &d) || !get_d(f, s_omega, &omega)
        || !get_d(f, s_b, &x) || !get_d(f, s_var_b, &var_b) || !get_d(f, s_q_omega, &q_omega))
      return NULL;
    if (!set_d(f, s_b, x + omega) || !set_d(f, s_var_b, var_b + 2 * c + d)
        || !set_d(f, s_cov, c + d) || !set_d(f, s_var_omega, d + q_omega))
      return NULL;
    if (!item_d(args[6], a, &x) || !put_d(args[6], a, x + omega)) return NULL;
    if (!item_d(args[7], a, &x) || !put_d(args[7], a, x + omega)) return NULL;
    if (!item_d(args[8], a, &x) || !put_d(args[8], a, x + q)) return NULL;
  }
  Py_RETURN_NONE;
}

static double floor30(double x) { return 1e-30 > x ? 1e-30 : x; }

/* take_moments(rates, prior_mean, prior_var, mean, var): RateFilter.take_moments of each
   filter in rates with its axis's entries of the four lists. */
static PyObject* take_moments(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 5 || !PyList_Check(args[0])) {
    PyErr_SetString(PyExc_TypeError,
                    "_belief.take_moments: (rates, prior_mean, prior_var, mean, var)");
    return NULL;
  }
  PyObject* rates = args[0];
  for (Py_ssize_t k = 0; k < PyList_GET_SIZE(rates); k++) {
    PyObject* f = PyList_GET_ITEM(rates, k);
    double b_minus, var_minus, b_plus, var_plus, a, c, omega, var_omega;
    if (!item_d(args[1], k, &b_minus) || !item_d(args[2], k, &var_minus)
        || !item_d(args[3], k, &b_plus) || !item_d(args[4], k, &var_plus))
      return NULL;
    if (!get_d(f, s_var_b, &a) || !get_d(f, s_cov, &c)) return NULL;
    c = c * sqrt(floor30(var_minus) / floor30(a));
    a = var_minus;
    if (var_plus < var_minus * (1.0 - 1e-9)) {
      if (!get_d(f, s_omega, &omega) || !get_d(f, s_var_omega, &var_omega)) return NULL;
      if (var_plus == 0.0 || var_minus == 0.0) {
        PyErr_SetString(PyExc_ZeroDivisionError, "float division by zero");
        return NULL;
      }
      const double r = 1.0 / (1.0 / var_plus - 1.0 / var_minus);
      const double z = r * (b_plus / var_plus - b_minus / var_minus);
      const double s = a + r;
      if (s == 0.0) {
        PyErr_SetString(PyExc_ZeroDivisionError, "float division by zero");
        return NULL;
      }
      const double kb = a / s, ko = c / s;
      if (!set_d(f, s_omega, omega + ko * (z - b_minus))) return NULL;
      const double a_new = (1 - kb) * a, c_new = (1 - kb) * c;
      if (!set_d(f, s_var_omega, var_omega - ko * c)) return NULL;
      a = a_new;
      c = c_new;
    }
    if (!set_d(f, s_cov, c * sqrt(floor30(var_plus) / floor30(a)))) return NULL;
    if (!set_d(f, s_b, b_plus) || !set_d(f, s_var_b, var_plus)) return NULL;
  }
  Py_RETURN_NONE;
}

/* take_rate(rates, rate_deg, std_deg): BeliefTracker.take_rate, each filter in rates (a
   list) updated by its axis's measured rate and std, Python's float operations in the
   method's order (std ** 2 as CPython's pow; a filter whose var_omega + r is not above 0
   left as it is). */
static PyObject* take_rate(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 3 || !PyList_Check(args[0])) {
    PyErr_SetString(PyExc_TypeError, "_belief.take_rate: (rates, rate_deg, std_deg)");
    return NULL;
  }
  PyObject* rates = args[0];
  for (Py_ssize_t a = 0; a < PyList_GET_SIZE(rates); a++) {
    PyObject* f = PyList_GET_ITEM(rates, a);
    double std, rate, var_omega, omega, cov;
    if (!item_d(args[2], a, &std) || !get_d(f, s_var_omega, &var_omega)) return NULL;
    double r;
    if (!py_pow2(std, &r)) return NULL;
    const double s = var_omega + r;
    if (!(s > 0.0)) continue;
    if (!item_d(args[1], a, &rate) || !get_d(f, s_omega, &omega)) return NULL;
    if (!set_d(f, s_omega, omega + var_omega / s * (rate - omega))) return NULL;
    if (!get_d(f, s_cov, &cov) || !get_d(f, s_var_omega, &var_omega)) return NULL;
    if (!set_d(f, s_cov, cov * r / s) || !set_d(f, s_var_omega, var_omega * r / s))
      return NULL;
  }
  Py_RETURN_NONE;
}

/* coasted(mean, g, rates): BeliefTracker.coasted_bearing, per axis (rates' length) the
   mean's offset mean[a] - g[a], the filter's omega and sqrt(max(var_omega, 0.0)) (Python's
   max: var_omega unless 0.0 compares greater), three lists. */
static PyObject* coasted(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 3 || !PyList_Check(args[2])) {
    PyErr_SetString(PyExc_TypeError, "_belief.coasted: (mean, g, rates)");
    return NULL;
  }
  PyObject* rates = args[2];
  const Py_ssize_t n = PyList_GET_SIZE(rates);
  PyObject* lists[3] = {PyList_New(n), PyList_New(n), PyList_New(n)};
  if (lists[0] == NULL || lists[1] == NULL || lists[2] == NULL) goto fail;
  for (Py_ssize_t a = 0; a < n; a++) {
    PyObject* f = PyList_GET_ITEM(rates, a);
    double mean, g, omega, var_omega;
    if (!item_d(args[0], a, &mean) || !item_d(args[1], a, &g) || !get_d(f, s_omega, &omega)
        || !get_d(f, s_var_omega, &var_omega))
      goto fail;
    const double values[3] = {mean - g, omega, sqrt(py_max(var_omega, 0.0))};
    for (int k = 0; k < 3; k++) {
      PyObject* v = PyFloat_FromDouble(values[k]);
      if (v == NULL) goto fail;
      PyList_SET_ITEM(lists[k], a, v);
    }
  }
  return Py_BuildValue("NNN", lists[0], lists[1], lists[2]);
fail:
  for (int k = 0; k < 3; k++) Py_XDECREF(lists[k]);
  return NULL;
}

/* evidence(h, spread, step, noise, turn): LightEvidence.evidence_of on a turn's fit (h, a
   list of one float per axis, and spread): 0 where |h|^2 <= 0.5 spread float(noise(turn))
   (noise a Python callable, asked as the method asks it), else 1 where h . step exceeds
   1e-9 sqrt(|h|^2 sum(x ** 2 for x in step)), else -1; Python's float operations in the
   method's order (sum() from 0, x ** 2 as CPython's pow). */
static PyObject* evidence(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 5 || !PyList_Check(args[0])) {
    PyErr_SetString(PyExc_TypeError, "_belief.evidence: (h, spread, step, noise, turn)");
    return NULL;
  }
  const Py_ssize_t n_axes = PyList_GET_SIZE(args[0]);
  if (n_axes != 1 && n_axes != 2) {
    PyErr_SetString(PyExc_ValueError, "_belief.evidence: h of one or two axes");
    return NULL;
  }
  double h0, h1 = 0.0, spread;
  if (!item_d(args[0], 0, &h0) || (n_axes == 2 && !item_d(args[0], 1, &h1))
      || !arg_d(args, 1, &spread))
    return NULL;
  const double length2 = n_axes == 1 ? h0 * h0 : h0 * h0 + h1 * h1;
  PyObject* asked = PyObject_CallOneArg(args[3], args[4]);
  if (asked == NULL) return NULL;
  const double noise = PyFloat_AsDouble(asked);
  Py_DECREF(asked);
  if (noise == -1.0 && PyErr_Occurred()) return NULL;
  if (length2 <= 0.5 * spread * noise) return PyLong_FromLong(0);
  const Py_ssize_t n = PySequence_Size(args[2]);
  if (n < 0) return NULL;
  if (n < n_axes) {
    PyErr_SetString(PyExc_IndexError, "list index out of range");
    return NULL;
  }
  double along = 0.0, squares = 0.0;
  for (Py_ssize_t k = 0; k < n; k++) {
    double x, x2;
    if (!item_d(args[2], k, &x) || !py_pow2(x, &x2)) return NULL;
    squares = k == 0 ? 0.0 + x2 : squares + x2;
    if (k == 0) along = h0 * x;
    if (k == 1 && n_axes == 2) along = along + h1 * x;
  }
  const double scale = sqrt(length2 * squares);
  return PyLong_FromLong(along > 1e-9 * scale ? 1 : -1);
}

/* finish(constants, q, half_span, mean, var, centre, amplitude): BeliefTracker._finish's
   arithmetic on the current moments, constants = (lo, hi, zoom_sigmas, sharp, flat, scan,
   a_min, a_max) (the zoom's span limits and the confidence's corners in deg). Returns
   (want, confidence, amplitude): want the spans per axis when the grid is to be re-zoomed
   (else None), the confidence and the scan's radius from the moments as they are. */
static PyObject* finish(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 7 || !PyTuple_Check(args[0]) || PyTuple_GET_SIZE(args[0]) != 8
      || !PyList_Check(args[2])) {
    PyErr_SetString(PyExc_TypeError, "_belief.finish: (constants, q, half_span, mean, var, "
                    "centre, amplitude)");
    return NULL;
  }
  double k[8];
  for (int i = 0; i < 8; i++) {
    k[i] = PyFloat_AsDouble(PyTuple_GET_ITEM(args[0], i));
    if (k[i] == -1.0 && PyErr_Occurred()) return NULL;
  }
  const double q = PyFloat_AsDouble(args[1]);
  double amplitude = PyFloat_AsDouble(args[6]);
  if (PyErr_Occurred()) return NULL;
  const Py_ssize_t n = PyList_GET_SIZE(args[2]);
  double want[2], largest = 0.0;
  int redo = 0;
  if (n < 1 || n > 2) {
    PyErr_SetString(PyExc_ValueError, "_belief.finish: one or two axes");
    return NULL;
  }
  for (Py_ssize_t a = 0; a < n; a++) {
    double h, m, v, c;
    if (!item_d(args[2], a, &h) || !item_d(args[3], a, &m) || !item_d(args[4], a, &v)
        || !item_d(args[5], a, &c))
      return NULL;
    if (v + q < 0.0) {
      PyErr_SetString(PyExc_ValueError, "math domain error");
      return NULL;
    }
    want[a] = py_min(k[1], py_max(k[0], k[2] * sqrt(v + q)));
    redo = redo || want[a] > 1.5 * h || want[a] < 0.4 * h || fabs(m - c) > 0.5 * h;
    largest = a == 0 ? v : py_max(largest, v);
  }
  if (largest < 0.0) {
    PyErr_SetString(PyExc_ValueError, "math domain error");
    return NULL;
  }
  const double s = sqrt(largest);
  const double confidence = py_min(1.0, py_max(0.0, (k[4] - s) / (k[4] - k[3])));
  if (k[5] != 0.0) {
    const double target = py_min(k[7], py_max(k[6], 2.0 * s));
    amplitude += 0.1 * (target - amplitude);
  }
  PyObject* spans = Py_None;
  Py_INCREF(spans);
  if (redo) {
    Py_DECREF(spans);
    spans = PyList_New(n);
    if (spans == NULL) return NULL;
    for (Py_ssize_t a = 0; a < n; a++) PyList_SET_ITEM(spans, a, PyFloat_FromDouble(want[a]));
  }
  return Py_BuildValue("Ndd", spans, confidence, amplitude);
}

/* gate(gimbal, centre, rates, rate_now, u, half_span, flat_r2[, w, hu0, hu1, table, per2]):
   BeliefTracker.supports_move's positions two periods on: None when every node is inside the
   in-view table's flat part for both (the move is made), else (move, hold), per axis the
   gimbal's axis relative to the grid's centre after a move and after a hold (deg); with the
   grid's weights, offsets and the in-view table (_fractions' arguments), their expected
   in-view fractions (u_move, u_hold) instead of the positions (uwoc_belief_in_view). */
static PyObject* gate(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if ((nargs != 7 && nargs != 12) || !PyList_Check(args[2])) {
    PyErr_SetString(PyExc_TypeError, "_belief.gate: (gimbal, centre, rates, rate_now, u, "
                    "half_span, flat_r2[, w, hu0, hu1, table, per2])");
    return NULL;
  }
  const double flat_r2 = PyFloat_AsDouble(args[6]);
  if (flat_r2 == -1.0 && PyErr_Occurred()) return NULL;
  const Py_ssize_t n = PyList_GET_SIZE(args[2]);
  if (n < 1 || n > 2) {
    PyErr_SetString(PyExc_ValueError, "_belief.gate: one or two axes");
    return NULL;
  }
  double move[2], hold[2], far_move = 0.0, far_hold = 0.0;
  for (Py_ssize_t a = 0; a < n; a++) {
    double r, g, c, omega, u, span;
    if (!item_d(args[3], a, &r) || !item_d(args[0], a, &g) || !item_d(args[1], a, &c)
        || !get_d(PyList_GET_ITEM(args[2], a), s_omega, &omega) || !item_d(args[4], a, &u)
        || !item_d(args[5], a, &span))
      return NULL;
    const double base = g - c - 2.0 * omega;
    move[a] = base + 2.0 * r + u;
    hold[a] = base + r;
    far_move += pow(fabs(move[a]) + span, 2.0);
    far_hold += pow(fabs(hold[a]) + span, 2.0);
  }
  if (py_max(far_move, far_hold) < flat_r2) Py_RETURN_NONE;
  if (nargs == 12) {
    double per2;
    if (!arg_d(args, 11, &per2)) return NULL;
    Py_buffer v[4];
    memset(v, 0, sizeof(v));
    for (int i = 0; i < 4; i++)
      if (!arg_buffer(args, 7 + i, &v[i], 0)) {
        release(v, 4);
        return NULL;
      }
    const Py_ssize_t points = v[1].len / (Py_ssize_t)sizeof(double);
    const Py_ssize_t table_n = v[3].len / (Py_ssize_t)sizeof(double);
    const Py_ssize_t need[4] = {n == 1 ? points : points * points, points, n == 1 ? 0 : points,
                                1};
    if (points < 2 || table_n < 1 || !check(v, need, 4)) {
      if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "_belief.gate: n >= 2, a table");
      release(v, 4);
      return NULL;
    }
    double out[2];
    uwoc_belief_in_view((int)n, (int)points, v[0].buf, v[1].buf, v[2].buf, move[0],
                        move[n - 1], hold[0], hold[n - 1], v[3].buf, (long)table_n, per2, out);
    release(v, 4);
    return Py_BuildValue("dd", out[0], out[1]);
  }
  if (n == 1) return Py_BuildValue("[d][d]", move[0], hold[0]);
  return Py_BuildValue("[dd][dd]", move[0], move[1], hold[0], hold[1]);
}

/* The first index of the sorted list ordered whose entry is not below x (right: not at or
   below x), as bisect.bisect_left (bisect_right); -1 on an error. */
static Py_ssize_t bisect_d(PyObject* ordered, double x, int right) {
  Py_ssize_t lo = 0, hi = PyList_GET_SIZE(ordered);
  while (lo < hi) {
    const Py_ssize_t mid = (lo + hi) / 2;
    double v;
    if (!item_d(ordered, mid, &v)) return -1;
    if (right ? x < v : !(v < x)) hi = mid; else lo = mid + 1;
  }
  return lo;
}

/* belief.py's _clipped: square appended to the list window and put in order into the list
   ordered (bisect.insort; past n entries the first of window leaves both), and *out =
   square, at most cap times the median of ordered (the middle entry, or the mean of the two
   middle ones) once it holds lag entries. 0 on an error. */
static int clipped(PyObject* window, PyObject* ordered, double square, long n, long lag,
                   double cap, double* out) {
  PyObject* item = PyFloat_FromDouble(square);
  if (item == NULL) return 0;
  const Py_ssize_t at = bisect_d(ordered, square, 1);
  const int put = at < 0 ? -1 : PyList_Append(window, item);
  const int sorted = put < 0 ? -1 : PyList_Insert(ordered, at, item);
  Py_DECREF(item);
  if (sorted < 0) return 0;
  if (PyList_GET_SIZE(window) > n) {
    double first;
    if (!item_d(window, 0, &first) || PySequence_DelItem(window, 0) < 0) return 0;
    const Py_ssize_t gone = bisect_d(ordered, first, 0);
    if (gone < 0 || PySequence_DelItem(ordered, gone) < 0) return 0;
  }
  const Py_ssize_t size = PyList_GET_SIZE(ordered), h = size / 2;
  *out = square;
  if (size < lag) return 1;
  double median, below;
  if (!item_d(ordered, h, &median)) return 0;
  if (size % 2 == 0) {
    if (!item_d(ordered, h - 1, &below)) return 0;
    median = 0.5 * (below + median);
  }
  *out = py_min(square, cap * median);
  return 1;
}

/* fading(residuals, squares, residual, constants, d1, dm): BeliefTracker._learn_fading's
   arithmetic, constants = (lag, alpha, gain_walk, window, cap) (FADING_LAG,
   1 / FADING_WINDOW, GAIN_WALK, FADING_WINDOW's differences, FADING_CLIP / CHI2_1_MEDIAN):
   residual appended to the list residuals (its first dropped past 2 lag + 1), the squared
   differences over lag and 2 lag clipped against their windows (squares, four lists: each
   lag's window and the same in order, clipped) and their running means moved by alpha.
   Returns (d1, dm, walk_L, white, scan_fading). */
static PyObject* fading(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  PyObject* squares[4];
  int lists = nargs == 6 && PyTuple_Check(args[1]) && PyTuple_GET_SIZE(args[1]) == 4;
  for (Py_ssize_t k = 0; lists && k < 4; k++) {
    squares[k] = PyTuple_GET_ITEM(args[1], k);
    lists = PyList_Check(squares[k]);
  }
  if (!lists || !PyList_Check(args[0]) || !PyTuple_Check(args[3])
      || PyTuple_GET_SIZE(args[3]) != 5) {
    PyErr_SetString(PyExc_TypeError,
                    "_belief.fading: (residuals, (window, ordered, window, ordered), residual, "
                    "(lag, alpha, gain_walk, window, cap), d1, dm)");
    return NULL;
  }
  PyObject* res = args[0];
  PyObject* constants = args[3];
  const long lag = PyLong_AsLong(PyTuple_GET_ITEM(constants, 0));
  if (lag == -1 && PyErr_Occurred()) return NULL;
  const double alpha = PyFloat_AsDouble(PyTuple_GET_ITEM(constants, 1));
  const double gain_walk = PyFloat_AsDouble(PyTuple_GET_ITEM(constants, 2));
  const long window = PyLong_AsLong(PyTuple_GET_ITEM(constants, 3));
  if (window == -1 && PyErr_Occurred()) return NULL;
  const double cap = PyFloat_AsDouble(PyTuple_GET_ITEM(constants, 4));
  double d1 = PyFloat_AsDouble(args[4]), dm = PyFloat_AsDouble(args[5]);
  if (PyErr_Occurred()) return NULL;
  if (lag < 1 || window < 1) {
    PyErr_SetString(PyExc_ValueError,
                    "_belief.fading: a lag and a window of at least one period");
    return NULL;
  }
  if (PyList_Append(res, args[2]) < 0) return NULL;
  if (PyList_GET_SIZE(res) > 2 * lag + 1 && PySequence_DelItem(res, 0) < 0) return NULL;
  const Py_ssize_t size = PyList_GET_SIZE(res);
  double last, other, square;
  if (size >= lag + 1) {
    if (!item_d(res, size - 1, &last) || !item_d(res, size - 1 - lag, &other)) return NULL;
    if (!clipped(squares[0], squares[1], pow(last - other, 2.0), window, lag, cap, &square))
      return NULL;
    d1 += alpha * (square - d1);
  }
  if (size == 2 * lag + 1) {
    if (!item_d(res, size - 1, &last) || !item_d(res, 0, &other)) return NULL;
    if (!clipped(squares[2], squares[3], pow(last - other, 2.0), window, lag, cap, &square))
      return NULL;
    dm += alpha * (square - dm);
  }
  const double q = py_max((dm - d1) / (double)lag, 0.0);
  return Py_BuildValue("ddddd", d1, dm, py_max(q, gain_walk),
                       py_max(0.5 * (d1 - (double)lag * q), 0.0), 0.5 * d1);
}

/* export(confidence, log_gain, gimbal, mean, g_next, rates[, out]): BeliefTracker._export's
   numbers as a list: [x1, phi, phidot, omega] (one axis, rates' length) or [x1, phi_p,
   phidot_p, phi_t, phidot_t, omega_p, omega_t], phi and omega scaled by the confidence;
   with out (a writable float64 buffer of 4 or 7 doubles: a new ndarray) written there
   instead, and out returned (no list for numpy to read back). */
static PyObject* export_x(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if ((nargs != 6 && nargs != 7) || !PyList_Check(args[5])) {
    PyErr_SetString(PyExc_TypeError,
                    "_belief.export: (confidence, log_gain, gimbal, mean, g_next, rates"
                    "[, out])");
    return NULL;
  }
  const double c = PyFloat_AsDouble(args[0]), log_gain = PyFloat_AsDouble(args[1]);
  if (PyErr_Occurred()) return NULL;
  const Py_ssize_t n = PyList_GET_SIZE(args[5]);
  if (n < 1 || n > 2) {
    PyErr_SetString(PyExc_ValueError, "_belief.export: one or two axes");
    return NULL;
  }
  double phi[2], phidot[2], omega[2];
  for (Py_ssize_t a = 0; a < n; a++) {
    double g, m, next, w;
    if (!item_d(args[2], a, &g) || !item_d(args[3], a, &m) || !item_d(args[4], a, &next)
        || !get_d(PyList_GET_ITEM(args[5], a), s_omega, &w))
      return NULL;
    omega[a] = c * w;
    phi[a] = c * (g - m);
    phidot[a] = next - omega[a];
  }
  errno = 0;
  const double x1 = exp(log_gain);
  if (errno == ERANGE && fabs(x1) > 1.0) {
    PyErr_SetString(PyExc_OverflowError, "math range error");
    return NULL;
  }
  if (nargs == 7) {
    Py_buffer view;
    if (!arg_buffer(args, 6, &view, 1)) return NULL;
    const Py_ssize_t need = 3 * n + 1;
    if (!check(&view, &need, 1)) {
      PyBuffer_Release(&view);
      return NULL;
    }
    double* x = view.buf;
    x[0] = x1;
    if (n == 1) {
      x[1] = phi[0]; x[2] = phidot[0]; x[3] = omega[0];
    } else {
      x[1] = phi[0]; x[2] = phidot[0]; x[3] = phi[1]; x[4] = phidot[1];
      x[5] = omega[0]; x[6] = omega[1];
    }
    PyBuffer_Release(&view);
    Py_INCREF(args[6]);
    return args[6];
  }
  if (n == 1) return Py_BuildValue("[dddd]", x1, phi[0], phidot[0], omega[0]);
  return Py_BuildValue("[ddddddd]", x1, phi[0], phidot[0], phi[1], phidot[1], omega[0],
                       omega[1]);
}

/* Python's round(x) of a float: the nearest integer, halves to even. */
static double py_round(double x) {
  double rounded = round(x);
  if (fabs(x - rounded) == 0.5) rounded = 2.0 * round(x / 2.0);
  return rounded;
}

/* process_scale(scale, nis, constants): BeliefTracker._learn_process's arithmetic on a
   finite nis, constants = (gain, nis_cap, scale_max, log_rebuild) (PROCESS_GAIN,
   PROCESS_NIS_CAP, PROCESS_SCALE_MAX, log PROCESS_REBUILD). Returns (the new scale, its
   level: the nearest whole power of PROCESS_REBUILD). */
static PyObject* process_scale(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 3 || !PyTuple_Check(args[2]) || PyTuple_GET_SIZE(args[2]) != 4) {
    PyErr_SetString(PyExc_TypeError, "_belief.process_scale: (scale, nis, (gain, nis_cap, "
                    "scale_max, log_rebuild))");
    return NULL;
  }
  double k[4];
  for (int i = 0; i < 4; i++) {
    k[i] = PyFloat_AsDouble(PyTuple_GET_ITEM(args[2], i));
    if (k[i] == -1.0 && PyErr_Occurred()) return NULL;
  }
  const double scale = PyFloat_AsDouble(args[0]), nis = PyFloat_AsDouble(args[1]);
  if (PyErr_Occurred()) return NULL;
  const double grown = scale * exp(k[0] * (py_min(nis, k[1]) - 1.0));
  const double kept = py_min(k[2], py_max(1.0, grown));
  if (!(kept > 0.0) || !isfinite(kept)) {
    PyErr_SetString(PyExc_ValueError, "math domain error");
    return NULL;
  }
  const double level = py_round(log(kept) / k[3]);
  return Py_BuildValue("dN", kept, PyLong_FromDouble(level));
}

/* window(logs, psi, log_v, psi_deg, turn): LightEvidence.sample's lists on a finite
   log_v: log_v appended to logs, axis a's angle psi_deg[a] to the list psi[a], the first of
   each dropped past turn samples. */
static PyObject* window(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 5 || !PyList_Check(args[0]) || !PyList_Check(args[1])) {
    PyErr_SetString(PyExc_TypeError, "_belief.window: (logs, psi, log_v, psi_deg, turn)");
    return NULL;
  }
  PyObject *logs = args[0], *psi = args[1];
  const Py_ssize_t turn = PyLong_AsSsize_t(args[4]);
  if (turn == -1 && PyErr_Occurred()) return NULL;
  double x = PyFloat_AsDouble(args[2]);
  if (x == -1.0 && PyErr_Occurred()) return NULL;
  PyObject* v = PyFloat_FromDouble(x);
  if (v == NULL || PyList_Append(logs, v) < 0) {
    Py_XDECREF(v);
    return NULL;
  }
  Py_DECREF(v);
  const Py_ssize_t n = PyList_GET_SIZE(psi);
  for (Py_ssize_t a = 0; a < n; a++) {
    PyObject* angles = PyList_GET_ITEM(psi, a);
    if (!PyList_Check(angles) || !item_d(args[3], a, &x)) {
      if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "_belief.window: lists");
      return NULL;
    }
    v = PyFloat_FromDouble(x);
    if (v == NULL || PyList_Append(angles, v) < 0) {
      Py_XDECREF(v);
      return NULL;
    }
    Py_DECREF(v);
  }
  if (PyList_GET_SIZE(logs) > turn) {
    if (PySequence_DelItem(logs, 0) < 0) return NULL;
    for (Py_ssize_t a = 0; a < n; a++)
      if (PySequence_DelItem(PyList_GET_ITEM(psi, a), 0) < 0) return NULL;
  }
  Py_RETURN_NONE;
}

/* posterior(out, centre, cell_var, pending): BeliefTracker._moments of the update's sums
   (out[1..4]: per axis the sums of b - centre and its square): (mean, var), lists of one
   float per axis (centre's length), var with the grid's cell and the pending walk. */
static PyObject* posterior(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 4 || !PyList_Check(args[1])) {
    PyErr_SetString(PyExc_TypeError, "_belief.posterior: (out, centre, cell_var, pending)");
    return NULL;
  }
  const Py_ssize_t n = PyList_GET_SIZE(args[1]);
  if (n < 1 || n > 2) {
    PyErr_SetString(PyExc_ValueError, "_belief.posterior: one or two axes");
    return NULL;
  }
  const double pending = PyFloat_AsDouble(args[3]);
  if (pending == -1.0 && PyErr_Occurred()) return NULL;
  Py_buffer view;
  if (PyObject_GetBuffer(args[0], &view, PyBUF_C_CONTIGUOUS) < 0) return NULL;
  if (view.len < 5 * (Py_ssize_t)sizeof(double)) {
    PyBuffer_Release(&view);
    PyErr_SetString(PyExc_ValueError, "_belief.posterior: out holds fewer than 5 doubles");
    return NULL;
  }
  double sums[4];
  memcpy(sums, (const double*)view.buf + 1, sizeof(sums));
  PyBuffer_Release(&view);
  double mean[2], var[2];
  for (Py_ssize_t a = 0; a < n; a++) {
    double c, cell;
    if (!item_d(args[1], a, &c) || !item_d(args[2], a, &cell)) return NULL;
    const double m = sums[2 * a], m2 = sums[2 * a + 1];
    mean[a] = c + m;
    var[a] = py_max(m2 - m * m, 0.0) + cell + pending;
  }
  if (n == 1) return Py_BuildValue("[d][d]", mean[0], var[0]);
  return Py_BuildValue("[dd][dd]", mean[0], mean[1], var[0], var[1]);
}

/* moving_scores(sq0, sq1, j_count, r0, r1, n, v, w, wv, xp, fp, right, qt0, qt1, x1, score):
   belief.c's uwoc_belief_moving_scores; sq1 None on one axis (then r1 is not used), qt0 and
   qt1 None without a quadrant's terms. Sizes: sq0 J r0 n, sq1 J r1 n, v w wv J, xp fp as
   many (2 or more), qt0 r0 n, qt1 r1 n, x1 and score r0 n (r1 n on two axes). */
static PyObject* moving_scores(PyObject* self, PyObject* args) {
  PyObject *o_sq1, *o_qt0, *o_qt1;
  int j_count, r0, r1, n;
  double right;
  Py_buffer v[11];
  memset(v, 0, sizeof(v));
  if (!PyArg_ParseTuple(args, "y*Oiiiiy*y*y*y*y*dOOw*w*", &v[0], &o_sq1, &j_count, &r0, &r1,
                        &n, &v[1], &v[2], &v[3], &v[4], &v[5], &right, &o_qt0, &o_qt1, &v[6],
                        &v[7])) {
    release(v, 8);
    return NULL;
  }
  const int two = o_sq1 != Py_None, quadrant = o_qt0 != Py_None;
  int count = 8;
  PyObject* result = NULL;
  double *gbuf = NULL, *slopes = NULL;
  if (j_count < 1 || r0 < 1 || n < 1 || (two && r1 < 1)) {
    PyErr_SetString(PyExc_ValueError, "_belief.moving_scores: empty grid");
    goto done;
  }
  if (two && PyObject_GetBuffer(o_sq1, &v[count++], PyBUF_SIMPLE) < 0) goto done;
  if (quadrant) {
    if (PyObject_GetBuffer(o_qt0, &v[count++], PyBUF_SIMPLE) < 0) goto done;
    if (two && PyObject_GetBuffer(o_qt1, &v[count++], PyBUF_SIMPLE) < 0) goto done;
  }
  const Py_ssize_t n_table = v[4].len / (Py_ssize_t)sizeof(double);
  const Py_ssize_t points = (Py_ssize_t)r0 * n * (two ? (Py_ssize_t)r1 * n : 1);
  Py_ssize_t need[11] = {(Py_ssize_t)j_count * r0 * n, j_count, j_count, j_count, n_table,
                         n_table, points, points};
  int k = 8;
  if (two) need[k++] = (Py_ssize_t)j_count * r1 * n;
  if (quadrant) {
    need[k++] = (Py_ssize_t)r0 * n;
    if (two) need[k++] = (Py_ssize_t)r1 * n;
  }
  if (n_table < 2) {
    PyErr_SetString(PyExc_ValueError, "_belief.moving_scores: a table of 2 or more");
    goto done;
  }
  if (!check(v, need, count)) goto done;
  gbuf = PyMem_Malloc((size_t)j_count * 4 * sizeof(double));
  slopes = PyMem_Malloc((size_t)(n_table - 1) * sizeof(double));
  if (gbuf == NULL || slopes == NULL) {
    PyErr_NoMemory();
    goto done;
  }
  k = 8;
  const double* sq1 = two ? v[k++].buf : NULL;
  const double* qt0 = quadrant ? v[k++].buf : NULL;
  const double* qt1 = quadrant && two ? v[k++].buf : NULL;
  uwoc_belief_moving_scores(two ? 2 : 1, j_count, r0, two ? r1 : 1, n, v[0].buf, sq1,
                            v[1].buf, v[2].buf, v[3].buf, (long)n_table, v[4].buf, v[5].buf,
                            right, qt0, qt1, gbuf, slopes, v[6].buf, v[7].buf);
  result = Py_None;
  Py_INCREF(result);
done:
  PyMem_Free(gbuf);
  PyMem_Free(slopes);
  release(v, count);
  return result;
}

static PyMethodDef methods[] = {
  {"ndtr", ndtr, METH_VARARGS,
   "The standard normal CDF over a buffer, scipy's arithmetic (belief.c: uwoc_belief_ndtr)."},
  {"exp", exp_into, METH_VARARGS,
   "exp over a buffer, the C library's bits (belief.c: uwoc_belief_exp_into)."},
  {"exp_replica", exp_replica, METH_NOARGS,
   "Whether the vector exp is the library's replica (belief.c: uwoc_belief_exp_replica)."},
  {"vector", vector, METH_O,
   "Whether the vector kernels run; -1 asks, 0 or 1 sets (belief.c: uwoc_belief_vector)."},
  {"ndtri", ndtri, METH_O,
   "The standard normal CDF's inverse, scipy's arithmetic (belief.c: uwoc_belief_ndtri)."},
  {"view_cosines", view_cosines, METH_VARARGS,
   "The in-view table's cosines (belief.c: uwoc_belief_view_cosines)."},
  {"view_table", view_table, METH_VARARGS,
   "The in-view table in one pass (belief.c: uwoc_belief_view_table)."},
  {"resample", resample, METH_VARARGS,
   "The re-zoom of the weights and gains, two axes (belief.c: uwoc_belief_resample)."},
  {"table_interp", table_interp, METH_VARARGS,
   "numpy.interp on an evenly spaced response table (belief.c: uwoc_belief_table_interp)."},
  {"moving_scores", moving_scores, METH_VARARGS,
   "The moving first-light fit's x1 and scores over its grid (belief.c: "
   "uwoc_belief_moving_scores)."},
  {"widen_table", widen_table, METH_VARARGS,
   "The likelihood's widening per table entry (belief.c: uwoc_belief_widen_table)."},
  {"interpolation", interpolation, METH_VARARGS,
   "The re-zoom's interpolation matrix (belief.c: uwoc_belief_interpolation)."},
  {"kernel", kernel, METH_VARARGS,
   "The diffusion's kernel (belief.c: uwoc_belief_kernel)."},
  {"diffuse", diffuse, METH_VARARGS,
   "The diffusion of the weights, two axes (belief.c: uwoc_belief_diffuse)."},
  {"turn_sums", (PyCFunction)(void (*)(void))turn_sums, METH_FASTCALL,
   "The light evidence's sums over a turn (belief.c: uwoc_belief_turn_sums)."},
  {"update", (PyCFunction)(void (*)(void))update, METH_FASTCALL,
   "One sample's grid update (belief.c: uwoc_belief_update)."},
  {"moments", moments, METH_VARARGS, "The weights' moments (belief.c: uwoc_belief_moments)."},
  {"qpd_terms", qpd_terms, METH_VARARGS,
   "A quadrant difference's term per node (belief.c: uwoc_belief_qpd_terms)."},
  {"in_view", in_view, METH_VARARGS,
   "The expected in-view fraction at two positions (belief.c: uwoc_belief_in_view)."},
  {"advance", (PyCFunction)(void (*)(void))advance, METH_FASTCALL,
   "The period's prediction of the scalar state (belief.py: BeliefTracker._advance)."},
  {"take_moments", (PyCFunction)(void (*)(void))take_moments, METH_FASTCALL,
   "The rate filters' update from the grid's moments (belief.py: RateFilter.take_moments)."},
  {"finish", (PyCFunction)(void (*)(void))finish, METH_FASTCALL,
   "The zoom check, the confidence and the scan's radius (belief.py: _finish)."},
  {"gate", (PyCFunction)(void (*)(void))gate, METH_FASTCALL,
   "The gate's positions after a move and a hold (belief.py: supports_move)."},
  {"fading", (PyCFunction)(void (*)(void))fading, METH_FASTCALL,
   "The fading's mean squares from the residuals (belief.py: _learn_fading)."},
  {"export", (PyCFunction)(void (*)(void))export_x, METH_FASTCALL,
   "What the controllers read, as a list (belief.py: _export)."},
  {"process_scale", (PyCFunction)(void (*)(void))process_scale, METH_FASTCALL,
   "The learnt process noise's scale and level (belief.py: _learn_process)."},
  {"gather_columns", gather_columns, METH_VARARGS,
   "Columns of a table gathered (belief.c: uwoc_belief_gather_columns; sway.py)."},
  {"row_sums", row_sums, METH_VARARGS,
   "Rows of a table summed and their heads gathered (belief.c: uwoc_belief_row_sums; "
   "sway.py)."},
  {"coasted", (PyCFunction)(void (*)(void))coasted, METH_FASTCALL,
   "Where the coasted posterior puts the transmitter (belief.py: coasted_bearing)."},
  {"evidence", (PyCFunction)(void (*)(void))evidence, METH_FASTCALL,
   "What a turn's fit says of a step (light_evidence.py: LightEvidence.evidence_of)."},
  {"turn_fit", (PyCFunction)(void (*)(void))turn_fit, METH_FASTCALL,
   "The light evidence's fit of the last turn (light_evidence.py: LightEvidence.fit)."},
  {"take_rate", (PyCFunction)(void (*)(void))take_rate, METH_FASTCALL,
   "The rate filters' update by a measured rate (belief.py: BeliefTracker.take_rate)."},
  {"window", (PyCFunction)(void (*)(void))window, METH_FASTCALL,
   "The light evidence's lists of the last turn (light_evidence.py: sample)."},
  {"posterior", (PyCFunction)(void (*)(void))posterior, METH_FASTCALL,
   "The posterior's moments from the update's sums (belief.py: _moments)."},
  {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
  PyModuleDef_HEAD_INIT, "_belief",
  "The belief tracker's grid arithmetic (uwoc_mj/tracking/belief.c).", -1, methods,
};

PyMODINIT_FUNC PyInit__belief(void) {
  PyObject* m = PyModule_Create(&module);
  if (m == NULL) return NULL;
  s_b = PyUnicode_InternFromString("b");
  s_omega = PyUnicode_InternFromString("omega");
  s_var_b = PyUnicode_InternFromString("var_b");
  s_cov = PyUnicode_InternFromString("cov");
  s_var_omega = PyUnicode_InternFromString("var_omega");
  s_q_omega = PyUnicode_InternFromString("q_omega");
  s_hypot = py_math_hypot();
  if (!s_b || !s_omega || !s_var_b || !s_cov || !s_var_omega || !s_q_omega || !s_hypot) {
    Py_DECREF(m);
    return NULL;
  }
  if (PyModule_AddIntConstant(m, "layout", uwoc_belief_layout()) < 0) {
    Py_DECREF(m);
    return NULL;
  }
  return m;
}
