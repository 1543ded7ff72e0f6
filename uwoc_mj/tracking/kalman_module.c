/*
  The Python module uwoc_mj.tracking._kalman: kalman.c's predict and update, built by the
  package's own build (setup.py, `pip install .` or `python setup.py build_ext --inplace`).

  x and P are C-contiguous float64 buffers changed in place (numpy arrays); F, B, Q, R are
  read as buffers; u, H and the innovation may be floats, sequences of floats or float64
  buffers (the trackers compute them in Python floats). A size that does not fit is a
  ValueError. uwoc_mj/tracking/kalman_native.py is the Python side.
*/
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>

int uwoc_kalman_layout(void);
int uwoc_kalman_max_n(void);
int uwoc_kalman_max_m(void);
void uwoc_kalman_predict(int n, int m, double* x, double* P, const double* F, const double* B,
                         const double* u, const double* Q);
int uwoc_kalman_update(int n, int m, double* x, double* P, const double* H, const double* y,
                       const double* R, int r_dim, double extra, double gate, int hold_gain,
                       int symmetrize, double* out);

#define MAX_VALUES 96

/* A float, a float64 buffer or a sequence of floats into out (at most `max` values). */
static int doubles(PyObject* o, double* out, Py_ssize_t max, Py_ssize_t* count) {
  if (PyFloat_Check(o) || PyLong_Check(o)) {
    out[0] = PyFloat_AsDouble(o);
    *count = 1;
    return !PyErr_Occurred();
  }
  if (PyObject_CheckBuffer(o)) {
    Py_buffer v;
    if (PyObject_GetBuffer(o, &v, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) return 0;
    const char* f = v.format;
    if (f != NULL && (f[0] == '<' || f[0] == '=' || f[0] == '@')) f++;
    if (v.itemsize != (Py_ssize_t)sizeof(double) || f == NULL || strcmp(f, "d") != 0) {
      PyBuffer_Release(&v);
      PyErr_SetString(PyExc_TypeError, "_kalman: a buffer must hold float64");
      return 0;
    }
    const Py_ssize_t n = v.len / (Py_ssize_t)sizeof(double);
    if (n > max) {
      PyBuffer_Release(&v);
      PyErr_Format(PyExc_ValueError, "_kalman: %zd values, at most %zd", n, max);
      return 0;
    }
    memcpy(out, v.buf, (size_t)n * sizeof(double));
    PyBuffer_Release(&v);
    *count = n;
    return 1;
  }
  PyObject* seq = PySequence_Fast(o, "_kalman: expected a float, a sequence or a buffer");
  if (seq == NULL) return 0;
  const Py_ssize_t n = PySequence_Fast_GET_SIZE(seq);
  if (n > max) {
    Py_DECREF(seq);
    PyErr_Format(PyExc_ValueError, "_kalman: %zd values, at most %zd", n, max);
    return 0;
  }
  PyObject** items = PySequence_Fast_ITEMS(seq);
  for (Py_ssize_t i = 0; i < n; i++) {
    out[i] = PyFloat_AsDouble(items[i]);
  }
  Py_DECREF(seq);
  if (PyErr_Occurred()) return 0;
  *count = n;
  return 1;
}

static void release(Py_buffer* views, int count) {
  for (int i = 0; i < count; i++) PyBuffer_Release(&views[i]);
}

static Py_ssize_t doubles_in(const Py_buffer* v) {
  return v->len / (Py_ssize_t)sizeof(double);
}

/* predict(x, P, F, B, u, Q): x <- F x + B u, P <- F P F' + Q, in place. */
static PyObject* predict(PyObject* self, PyObject* args) {
  PyObject* u_obj;
  Py_buffer v[5];
  memset(v, 0, sizeof(v));
  if (!PyArg_ParseTuple(args, "w*w*y*y*Oy*", &v[0], &v[1], &v[2], &v[3], &u_obj, &v[4])) {
    release(v, 5);
    return NULL;
  }
  double u[MAX_VALUES];
  Py_ssize_t m = 0;
  const Py_ssize_t n = doubles_in(&v[0]);
  if (!doubles(u_obj, u, uwoc_kalman_max_m() * 4, &m)) {
    release(v, 5);
    return NULL;
  }
  if (n < 1 || n > uwoc_kalman_max_n() || doubles_in(&v[1]) != n * n ||
      doubles_in(&v[2]) != n * n || doubles_in(&v[3]) != n * m || doubles_in(&v[4]) != n * n) {
    PyErr_Format(PyExc_ValueError,
                 "_kalman.predict: sizes do not fit (x %zd, P %zd, F %zd, B %zd, u %zd, Q %zd)",
                 n, doubles_in(&v[1]), doubles_in(&v[2]), doubles_in(&v[3]), m,
                 doubles_in(&v[4]));
    release(v, 5);
    return NULL;
  }
  uwoc_kalman_predict((int)n, (int)m, v[0].buf, v[1].buf, v[2].buf, v[3].buf, u, v[4].buf);
  release(v, 5);
  Py_RETURN_NONE;
}

/* update(x, P, H, y, R, extra, gate, hold_gain, symmetrize) -> (status, nis, y_0, S_00,
   log|det S|); kalman.c's uwoc_kalman_update says what each status means. */
static PyObject* update(PyObject* self, PyObject* args) {
  PyObject *h_obj, *y_obj;
  double extra, gate;
  int hold_gain, symmetrize;
  Py_buffer v[3];
  memset(v, 0, sizeof(v));
  if (!PyArg_ParseTuple(args, "w*w*OOy*ddpp", &v[0], &v[1], &h_obj, &y_obj, &v[2], &extra,
                        &gate, &hold_gain, &symmetrize)) {
    release(v, 3);
    return NULL;
  }
  double H[MAX_VALUES * 2], y[MAX_VALUES];
  Py_ssize_t nh = 0, m = 0;
  const Py_ssize_t n = doubles_in(&v[0]);
  if (!doubles(y_obj, y, uwoc_kalman_max_m(), &m) || !doubles(h_obj, H, MAX_VALUES * 2, &nh)) {
    release(v, 3);
    return NULL;
  }
  const Py_ssize_t r_size = doubles_in(&v[2]);
  Py_ssize_t r_dim = (Py_ssize_t)(sqrt((double)r_size) + 0.5);
  if (n < 1 || n > uwoc_kalman_max_n() || m < 1 || doubles_in(&v[1]) != n * n ||
      nh != m * n || r_dim * r_dim != r_size || r_dim < m) {
    PyErr_Format(PyExc_ValueError,
                 "_kalman.update: sizes do not fit (x %zd, P %zd, H %zd, y %zd, R %zd)", n,
                 doubles_in(&v[1]), nh, m, r_size);
    release(v, 3);
    return NULL;
  }
  double out[4];
  const int status = uwoc_kalman_update((int)n, (int)m, v[0].buf, v[1].buf, H, y, v[2].buf,
                                        (int)r_dim, extra, gate, hold_gain, symmetrize, out);
  release(v, 3);
  return Py_BuildValue("(idddd)", status, out[0], out[1], out[2], out[3]);
}

static PyMethodDef methods[] = {
  {"predict", predict, METH_VARARGS, "x <- F x + B u, P <- F P F' + Q in place (kalman.c)."},
  {"update", update, METH_VARARGS,
   "One Joseph-form update in place; (status, nis, y_0, S_00, log|det S|) (kalman.c)."},
  {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
  PyModuleDef_HEAD_INIT, "_kalman",
  "The small Kalman filters' predict and update (uwoc_mj/tracking/kalman.c).", -1, methods,
};

PyMODINIT_FUNC PyInit__kalman(void) {
  PyObject* mod = PyModule_Create(&module);
  if (mod == NULL) return NULL;
  if (PyModule_AddIntConstant(mod, "layout", uwoc_kalman_layout()) < 0 ||
      PyModule_AddIntConstant(mod, "max_n", uwoc_kalman_max_n()) < 0 ||
      PyModule_AddIntConstant(mod, "max_m", uwoc_kalman_max_m()) < 0) {
    Py_DECREF(mod);
    return NULL;
  }
  return mod;
}
