/* uwoc_mj.api._env: the Gymnasium task's step read out in one call (uwoc_mj/api/env.py), and
   its action taken in another (act, below).

   observe(out, offset, trace, k, index, qpos, qvel, gimbal, unit, encoder, spans, rate_limit,
           effort_weight) -> (reward, info values)

   reads row k of the trace (a C-contiguous (rows, columns) float64 array, or its held buffer)
   at the columns `index` (a tuple of ints: the reward's four, the info's, the observation's
   head and tail; `spans` = (reward end, info end, head end) in it), writes the observation
   into `out` (float64, flat) from `offset`: the head, the scan stage's angles and the gimbal's
   (qpos at gimbal's scan entries, then `encoder`'s (pan, tilt) angles), its rates (qvel at
   gimbal's dof entries, in whole `unit`s when unit is not 0 and the rate is finite), then the
   tail, each NaN made 0; `gimbal` is (scan pan, scan tilt, pan dof, tilt dof) with two axes,
   (scan pan, pan dof) with one. Returns the reward of the row (the received power relative to
   aligned, 10^(-loss/10), 0 without line of sight, less effort_weight times the squared rate
   commands over the rate limit) and the info columns as a list of floats. The same operations
   in the same order as its Python reference, env.observe_python (tests/test_env_native.py
   holds them to each other bit for bit); compiled with -ffp-contract=off (setup.py). */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>

#include "../py_buffer.h"

/* An array argument's float64 buffer: 1, else 0 with an error set naming `what`. */
static int float64_of(PyObject* obj, Py_buffer* view, int writable, const char* what) {
  const int got = uwoc_float64(obj, view, writable);
  if (got < 0) PyErr_Format(PyExc_ValueError, "_env.observe: %s: expected a float64 array", what);
  return got > 0;
}

/* index[i] as a column number below `limit`: >= 0, else -1 with an error set. */
static Py_ssize_t column(PyObject* tuple, Py_ssize_t i, Py_ssize_t limit) {
  const Py_ssize_t at = PyLong_AsSsize_t(PyTuple_GET_ITEM(tuple, i));
  if (at == -1 && PyErr_Occurred()) return -1;
  if (at < 0 || at >= limit) {
    PyErr_Format(PyExc_IndexError, "_env.observe: index %zd outside 0..%zd", at, limit - 1);
    return -1;
  }
  return at;
}

/* A rate in whole units into *out, as Servo.reported_rate (env.py's observe_python) rounds
   it: 1, else 0 with Python's error for math.floor of an infinity (a finite rate whose count
   of units overflows). */
static int reported(double rate, double unit, double* out) {
  *out = rate;
  if (unit != 0.0 && rate - rate == 0.0) {
    const double units = rate / unit + 0.5;
    if (isinf(units)) {
      PyErr_SetString(PyExc_OverflowError, "cannot convert float infinity to integer");
      return 0;
    }
    *out = floor(units) * unit;
  }
  return 1;
}

static PyObject* observe(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  (void)self;
  if (nargs != 13) {
    PyErr_Format(PyExc_TypeError, "_env.observe: expected 13 arguments, got %zd", nargs);
    return NULL;
  }
  PyObject *index = args[4], *gimbal = args[7], *encoder = args[9], *spans = args[10];
  if (!PyTuple_CheckExact(index) || !PyTuple_CheckExact(gimbal) ||
      !PyTuple_CheckExact(encoder) || !PyTuple_CheckExact(spans) ||
      PyTuple_GET_SIZE(spans) != 3 || PyTuple_GET_SIZE(encoder) != 2 ||
      (PyTuple_GET_SIZE(gimbal) != 4 && PyTuple_GET_SIZE(gimbal) != 2)) {
    PyErr_SetString(PyExc_TypeError,
                    "_env.observe: index, gimbal (4 or 2), encoder (2) and spans (3) must be "
                    "tuples");
    return NULL;
  }
  const Py_ssize_t offset = PyLong_AsSsize_t(args[1]);
  const Py_ssize_t k = PyLong_AsSsize_t(args[3]);
  const double unit = PyFloat_AsDouble(args[8]);
  const double pan = PyFloat_AsDouble(PyTuple_GET_ITEM(encoder, 0));
  const double tilt = PyFloat_AsDouble(PyTuple_GET_ITEM(encoder, 1));
  const double rate_limit = PyFloat_AsDouble(args[11]);
  const double effort_weight = PyFloat_AsDouble(args[12]);
  if (PyErr_Occurred()) return NULL;
  const Py_ssize_t count = PyTuple_GET_SIZE(index);
  Py_ssize_t span[3];
  for (int i = 0; i < 3; i++) {
    span[i] = PyLong_AsSsize_t(PyTuple_GET_ITEM(spans, i));
    if (span[i] == -1 && PyErr_Occurred()) return NULL;
  }
  if (span[0] != 4 || span[1] < span[0] || span[2] < span[1] || count < span[2]) {
    PyErr_SetString(PyExc_ValueError, "_env.observe: spans must be (4, info end, head end) "
                                      "within the index");
    return NULL;
  }
  const int two = PyTuple_GET_SIZE(gimbal) == 4;
  const Py_ssize_t n_obs = (span[2] - span[1]) + (two ? 6 : 3) + (count - span[2]);
  Py_buffer out_view, trace_view, qpos_view, qvel_view;
  if (!float64_of(args[0], &out_view, 1, "out")) return NULL;
  int have_trace = 0, have_qpos = 0, have_qvel = 0;
  PyObject* result = NULL;
  double* values = NULL;
  if (!(have_trace = float64_of(args[2], &trace_view, 0, "trace")) ||
      !(have_qpos = float64_of(args[5], &qpos_view, 0, "qpos")) ||
      !(have_qvel = float64_of(args[6], &qvel_view, 0, "qvel")))
    goto done;
  if (trace_view.ndim != 2 || trace_view.shape == NULL) {
    PyErr_SetString(PyExc_ValueError, "_env.observe: trace: expected a 2-D array");
    goto done;
  }
  const Py_ssize_t n_rows = trace_view.shape[0], n_columns = trace_view.shape[1];
  if (k < 0 || k >= n_rows) {
    if (!PyErr_Occurred())
      PyErr_Format(PyExc_IndexError, "_env.observe: row %zd outside 0..%zd", k, n_rows - 1);
    goto done;
  }
  const Py_ssize_t out_length = out_view.len / (Py_ssize_t)sizeof(double);
  if (offset < 0 || offset + n_obs > out_length) {
    if (!PyErr_Occurred())
      PyErr_Format(PyExc_IndexError, "_env.observe: %zd values from %zd outside out's %zd",
                   n_obs, offset, out_length);
    goto done;
  }
  values = (double*)PyMem_Malloc((size_t)(count > 0 ? count : 1) * sizeof(double));
  if (values == NULL) {
    PyErr_NoMemory();
    goto done;
  }
  const double* row = (const double*)trace_view.buf + k * n_columns;
  for (Py_ssize_t i = 0; i < count; i++) {
    const Py_ssize_t at = column(index, i, n_columns);
    if (at < 0) goto done;
    values[i] = row[at];
  }
  /* The gimbal's entries: the scan stage's angles, the encoder's, the reported rates. */
  const double* qpos = (const double*)qpos_view.buf;
  const double* qvel = (const double*)qvel_view.buf;
  const Py_ssize_t nq = qpos_view.len / (Py_ssize_t)sizeof(double);
  const Py_ssize_t nv = qvel_view.len / (Py_ssize_t)sizeof(double);
  double middle[6];
  if (two) {
    Py_ssize_t scan_pan, scan_tilt, pan_dof, tilt_dof;
    if ((scan_pan = column(gimbal, 0, nq)) < 0 || (scan_tilt = column(gimbal, 1, nq)) < 0 ||
        (pan_dof = column(gimbal, 2, nv)) < 0 || (tilt_dof = column(gimbal, 3, nv)) < 0)
      goto done;
    middle[0] = qpos[scan_pan];
    middle[1] = qpos[scan_tilt];
    middle[2] = pan;
    middle[3] = tilt;
    if (!reported(qvel[pan_dof], unit, &middle[4]) ||
        !reported(qvel[tilt_dof], unit, &middle[5]))
      goto done;
  } else {
    Py_ssize_t scan_pan, pan_dof;
    if ((scan_pan = column(gimbal, 0, nq)) < 0 || (pan_dof = column(gimbal, 1, nv)) < 0)
      goto done;
    middle[0] = qpos[scan_pan];
    middle[1] = pan;
    if (!reported(qvel[pan_dof], unit, &middle[2])) goto done;
  }
  double* obs = (double*)out_view.buf + offset;
  Py_ssize_t j = 0;
  for (Py_ssize_t i = span[1]; i < span[2]; i++) obs[j++] = values[i];
  for (int i = 0; i < (two ? 6 : 3); i++) obs[j++] = middle[i];
  for (Py_ssize_t i = span[2]; i < count; i++) obs[j++] = values[i];
  for (Py_ssize_t i = 0; i < n_obs; i++)
    if (obs[i] != obs[i]) obs[i] = 0.0;
  /* The reward, as Python's float operations give it (10.0 ** x: C's pow, an overflow
     Python's OverflowError). */
  double power = 0.0;
  if (values[1] > 0.5) {
    const double x = -values[0] / 10.0;
    power = x != x ? x : pow(10.0, x); /* float_pow gives a NaN exponent back as it is */
    if (isinf(power) && isfinite(x)) {
      PyErr_SetString(PyExc_OverflowError, "(34, 'Numerical result out of range')");
      goto done;
    }
  }
  const double pan_cmd = values[2] / rate_limit, tilt_cmd = values[3] / rate_limit;
  const double reward = power - effort_weight * (pan_cmd * pan_cmd + tilt_cmd * tilt_cmd);
  PyObject* info = PyList_New(span[1] - span[0]);
  if (info == NULL) goto done;
  for (Py_ssize_t i = span[0]; i < span[1]; i++) {
    PyObject* item = PyFloat_FromDouble(values[i]);
    if (item == NULL) {
      Py_DECREF(info);
      goto done;
    }
    PyList_SET_ITEM(info, i - span[0], item);
  }
  PyObject* got = PyFloat_FromDouble(reward);
  if (got == NULL) {
    Py_DECREF(info);
    goto done;
  }
  result = PyTuple_Pack(2, got, info);
  Py_DECREF(got);
  Py_DECREF(info);
done:
  PyMem_Free(values);
  if (have_qvel) PyBuffer_Release(&qvel_view);
  if (have_qpos) PyBuffer_Release(&qpos_view);
  if (have_trace) PyBuffer_Release(&trace_view);
  PyBuffer_Release(&out_view);
  return result;
}

/* act(action, offset, n, scale, limit, to_deg) -> (target, clipped) or None: the n entries
   of `action` (a C-contiguous float64 buffer, flat) from `offset` as the rate command a step
   takes, env.act_python's operations: each times `scale` (rad/s), clipped to +-`limit` as
   Python's min(limit, max(-limit, x)) clips it, then times `to_deg` (deg per period), with
   whether any was clipped; None when one is not finite, or `action` is not such a buffer
   (the caller's general path then says what it makes of it). */
static PyObject* act(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  (void)self;
  if (nargs != 6) {
    PyErr_Format(PyExc_TypeError, "_env.act: expected 6 arguments, got %zd", nargs);
    return NULL;
  }
  const Py_ssize_t offset = PyLong_AsSsize_t(args[1]);
  const Py_ssize_t n = PyLong_AsSsize_t(args[2]);
  const double scale = PyFloat_AsDouble(args[3]);
  const double limit = PyFloat_AsDouble(args[4]);
  const double to_deg = PyFloat_AsDouble(args[5]);
  if (PyErr_Occurred()) return NULL;
  if (n < 1 || n > 2) {
    PyErr_Format(PyExc_ValueError, "_env.act: expected 1 or 2 axes, got %zd", n);
    return NULL;
  }
  Py_buffer view;
  if (PyCapsule_CheckExact(args[0]) || uwoc_float64(args[0], &view, 0) <= 0) {
    PyErr_Clear(); /* not a contiguous float64 buffer: the general path's */
    Py_RETURN_NONE;
  }
  const Py_ssize_t length = view.len / (Py_ssize_t)sizeof(double);
  if (offset < 0 || offset + n > length) {
    PyBuffer_Release(&view);
    PyErr_Format(PyExc_IndexError, "_env.act: %zd values from %zd outside %zd", n, offset,
                 length);
    return NULL;
  }
  double wanted[2], sent[2];
  int clipped = 0;
  for (Py_ssize_t i = 0; i < n; i++) wanted[i] = ((const double*)view.buf)[offset + i];
  PyBuffer_Release(&view);
  for (Py_ssize_t i = 0; i < n; i++)
    if (!isfinite(wanted[i])) Py_RETURN_NONE;
  PyObject* target = PyList_New(n);
  if (target == NULL) return NULL;
  for (Py_ssize_t i = 0; i < n; i++) {
    const double rate = wanted[i] * scale;
    const double above = rate > -limit ? rate : -limit; /* max(-limit, rate) */
    sent[i] = above < limit ? above : limit;            /* min(limit, above) */
    clipped |= sent[i] != rate;
    PyObject* item = PyFloat_FromDouble(sent[i] * to_deg);
    if (item == NULL) {
      Py_DECREF(target);
      return NULL;
    }
    PyList_SET_ITEM(target, i, item);
  }
  PyObject* result = Py_BuildValue("(NO)", target, clipped ? Py_True : Py_False);
  return result;
}

static PyMethodDef methods[] = {
    {"observe", (PyCFunction)(void (*)(void))observe, METH_FASTCALL,
     "The observation written, the reward and the info columns of a step (env_module.c)."},
    {"act", (PyCFunction)(void (*)(void))act, METH_FASTCALL,
     "A step's action as the rate command it takes, or None (env_module.c)."},
    {"hold", (PyCFunction)(void (*)(void))uwoc_hold, METH_FASTCALL,
     "An array's float64 buffer held once (py_buffer.h)."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_env",
                                    "The Gymnasium task's step read out (env_module.c).", -1,
                                    methods};

/* What env.py checks before it uses the module: its arguments' layout. */
#define UWOC_ENV_LAYOUT 2

PyMODINIT_FUNC PyInit__env(void) {
  PyObject* m = PyModule_Create(&module);
  if (m == NULL) return NULL;
  if (PyModule_AddIntConstant(m, "layout", UWOC_ENV_LAYOUT) < 0) {
    Py_DECREF(m);
    return NULL;
  }
  return m;
}
