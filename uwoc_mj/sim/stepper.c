/*
  A whole control period's physics in one call, for uwoc_mj.sim._tick (registered by
  tick_module.c): sim/loop.py's ClosedLoop.step_period without the Python between MuJoCo's
  calls (the binding's four calls a period, about 42 000 instructions of argument conversion,
  error interception, GIL hand-over and the loop's own Python: docs/performance.md).

  - stepper_bind(model, data, model_address, data_address, mj_step1, mj_step2, mj_step,
    set_tls_log_handler, get_global_log_handler, fatal_error, steps, switch_step, seconds):
    a handle on one world's stepping: the mjModel and mjData pointers (model._address,
    data._address) and MuJoCo's own functions (their addresses in the libmujoco the mujoco
    package loaded), kept with references to model and data; fatal_error the exception a
    MuJoCo error raises (mujoco.FatalError, as the binding raises it); steps the physics steps
    of a period, switch_step the receiver's command stage's (ServoCommand.switch_step);
    seconds a tuple of (stage, (pan, pan_i, tilt, tilt_i)), one per end with a gimbal, in the
    loop's order of ends: the stage whose `second` Goal Velocities go into those actuators of
    ctrl at switch_step (servo_command.send_second).
  - step_period(handle, tick, loop): ClosedLoop.step_tick, then ClosedLoop.step_between_ticks
    from 1 to steps, as the Python methods do them: mj_step1, tick() (the loop's _tick, a
    Python callable), mj_step2; False when loop.error is then set (the tick failed: no further
    step); else the steps up to switch_step, the second Goal Velocities (ClosedLoop
    ._send_second: none when loop.trace.rows is 0), the rest of the period; True. An
    exception from tick() propagates at once (mj_step2 not done, as in step_tick).
  - step_across(handle, tick, loop): ClosedLoop.step_across, the Gymnasium task's step: the
    rest of a period after its tick (step_between_ticks from 1 to steps, the second Goal
    Velocities as _send_second gives them: none when loop.trace.rows is 0 or loop.error is
    set), then the physics step that carries the next tick (mj_step1, tick(), mj_step2);
    None. The caller reads loop.error after it, as after step_tick.

  Each call into MuJoCo is made as the binding makes it: the GIL released, a thread-local log
  handler installed (MuJoCo's private _mjPRIVATE_setTlsLogHandler, which the binding itself
  uses) that forwards warnings to the handler that was active before it (the loop's warning
  log, sim/mujoco_log.py) and turns an error into fatal_error with MuJoCo's message, by a
  longjmp back to the call (MuJoCo's errors do not return). The physics is MuJoCo's own
  mj_step1, mj_step2 and mj_step, so its numbers are the Python methods' bit for bit
  (tests/test_stepper.py).
*/
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <setjmp.h>
#include <stdint.h>
#include <stdio.h>
#include <mujoco/mujoco.h>

typedef void (*step_fn)(const mjModel*, mjData*);
typedef mjfLogHandler (*set_tls_fn)(mjfLogHandler);
typedef mjfLogHandler (*get_global_fn)(void);

#define STEPPER_CAPSULE "uwoc_mj.sim._tick.stepper"
#define MAX_ENDS 2

typedef struct {
  PyObject* keep; /* (model, data, fatal_error, seconds' stages, interned names) */
  const mjModel* m;
  mjData* d;
  step_fn step1, step2, step;
  set_tls_fn set_tls;
  get_global_fn get_global;
  PyObject* fatal_error;
  int steps, switch_step, n_ends;
  PyObject* stage[MAX_ENDS];
  int act[MAX_ENDS][4];
  PyObject *name_error, *name_trace, *name_rows, *name_second;
} Stepper;

static _Thread_local jmp_buf error_jump;
static _Thread_local char error_message[2048];
static _Thread_local mjfLogHandler error_forward = NULL;

/* The thread-local handler while MuJoCo runs: errors back to the call, the rest forwarded. */
static void on_log(const mjLogMessage* msg) {
  if (msg->level != mjLOG_ERROR) {
    if (error_forward != NULL) error_forward(msg);
    return;
  }
  if (msg->func != NULL) {
    snprintf(error_message, sizeof(error_message), "%s: %s", msg->func, msg->subject);
  } else {
    snprintf(error_message, sizeof(error_message), "%s", msg->subject);
  }
  longjmp(error_jump, 1);
}

/* MuJoCo's fn n times (n >= 1) as the binding calls it; 0 with fatal_error set on an error. */
static int physics(const Stepper* s, step_fn fn, int n) {
  const mjfLogHandler previous = s->set_tls(on_log);
  const mjfLogHandler forward_before = error_forward;
  error_forward = previous != NULL ? previous : s->get_global();
  PyThreadState* volatile saved = PyEval_SaveThread();
  if (setjmp(error_jump) == 0) {
    for (int i = 0; i < n; i++) fn(s->m, s->d);
    PyEval_RestoreThread(saved);
    error_forward = forward_before;
    s->set_tls(previous);
    return 1;
  }
  PyEval_RestoreThread(saved);
  error_forward = forward_before;
  s->set_tls(previous);
  PyErr_SetString(s->fatal_error, error_message);
  return 0;
}

int uwoc_stepper_mujoco_version(void) { return mjVERSION_HEADER; }

static void stepper_free(PyObject* capsule) {
  Stepper* s = (Stepper*)PyCapsule_GetPointer(capsule, STEPPER_CAPSULE);
  if (s == NULL) return;
  Py_XDECREF(s->keep);
  PyMem_Free(s);
}

static void* address_of(PyObject* arg, const char* what) {
  void* address = PyLong_AsVoidPtr(arg);
  if (address == NULL && !PyErr_Occurred())
    PyErr_Format(PyExc_ValueError, "_tick.stepper_bind: a null address for %s", what);
  return address;
}

PyObject* uwoc_stepper_bind(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  (void)self;
  if (nargs != 13) {
    PyErr_Format(PyExc_TypeError, "_tick.stepper_bind: expected 13 arguments, got %zd",
                 nargs);
    return NULL;
  }
  static const char* what[7] = {"the model", "the data", "mj_step1", "mj_step2", "mj_step",
                                "the log handler's setter", "the global log handler"};
  void* address[7];
  for (int i = 0; i < 7; i++) {
    address[i] = address_of(args[2 + i], what[i]);
    if (address[i] == NULL) return NULL;
  }
  if (!PyExceptionClass_Check(args[9])) {
    PyErr_SetString(PyExc_TypeError, "_tick.stepper_bind: fatal_error must be an exception");
    return NULL;
  }
  const long steps = PyLong_AsLong(args[10]);
  if (steps == -1 && PyErr_Occurred()) return NULL;
  const long switch_step = PyLong_AsLong(args[11]);
  if (switch_step == -1 && PyErr_Occurred()) return NULL;
  if (steps < 1 || steps > INT_MAX) {
    PyErr_SetString(PyExc_ValueError, "_tick.stepper_bind: steps must be a positive int");
    return NULL;
  }
  if (!PyTuple_CheckExact(args[12]) || PyTuple_GET_SIZE(args[12]) > MAX_ENDS) {
    PyErr_Format(PyExc_TypeError, "_tick.stepper_bind: seconds must be a tuple of at most %d "
                 "(stage, actuators)", MAX_ENDS);
    return NULL;
  }
  Stepper* s = (Stepper*)PyMem_Calloc(1, sizeof(Stepper));
  if (s == NULL) return PyErr_NoMemory();
  s->m = (const mjModel*)address[0];
  s->d = (mjData*)address[1];
  s->step1 = (step_fn)address[2];
  s->step2 = (step_fn)address[3];
  s->step = (step_fn)address[4];
  s->set_tls = (set_tls_fn)address[5];
  s->get_global = (get_global_fn)address[6];
  s->fatal_error = args[9];
  s->steps = (int)steps;
  s->switch_step = switch_step < INT_MIN ? INT_MIN : switch_step > INT_MAX ? INT_MAX
                                                                            : (int)switch_step;
  s->n_ends = (int)PyTuple_GET_SIZE(args[12]);
  for (int e = 0; e < s->n_ends; e++) {
    PyObject* pair = PyTuple_GET_ITEM(args[12], e);
    PyObject* ids = PyTuple_Check(pair) && PyTuple_GET_SIZE(pair) == 2
                        ? PyTuple_GET_ITEM(pair, 1) : NULL;
    if (ids == NULL || !PyTuple_Check(ids) || PyTuple_GET_SIZE(ids) != 4) {
      PyMem_Free(s);
      PyErr_SetString(PyExc_TypeError, "_tick.stepper_bind: each of seconds must be (stage, "
                      "(pan, pan_i, tilt, tilt_i))");
      return NULL;
    }
    s->stage[e] = PyTuple_GET_ITEM(pair, 0);
    for (int i = 0; i < 4; i++) {
      const long id = PyLong_AsLong(PyTuple_GET_ITEM(ids, i));
      if (id == -1 && PyErr_Occurred()) {
        PyMem_Free(s);
        return NULL;
      }
      if (id < 0 || id >= s->m->nu) {
        PyMem_Free(s);
        PyErr_Format(PyExc_ValueError, "_tick.stepper_bind: actuator %ld outside the "
                     "model's %d", id, s->m->nu);
        return NULL;
      }
      s->act[e][i] = (int)id;
    }
  }
  s->name_error = PyUnicode_InternFromString("error");
  s->name_trace = PyUnicode_InternFromString("trace");
  s->name_rows = PyUnicode_InternFromString("rows");
  s->name_second = PyUnicode_InternFromString("second");
  if (s->name_error == NULL || s->name_trace == NULL || s->name_rows == NULL ||
      s->name_second == NULL) {
    Py_XDECREF(s->name_error);
    Py_XDECREF(s->name_trace);
    Py_XDECREF(s->name_rows);
    Py_XDECREF(s->name_second);
    PyMem_Free(s);
    return NULL;
  }
  /* The references the pointers need: the model, data, the exception, the seconds (their
     stages) and the names (the tuple owns them). */
  s->keep = Py_BuildValue("(OOOONNNN)", args[0], args[1], args[9], args[12], s->name_error,
                          s->name_trace, s->name_rows, s->name_second);
  if (s->keep == NULL) {
    PyMem_Free(s);
    return NULL;
  }
  PyObject* capsule = PyCapsule_New(s, STEPPER_CAPSULE, stepper_free);
  if (capsule == NULL) {
    Py_DECREF(s->keep);
    PyMem_Free(s);
  }
  return capsule;
}

/* The loop's rows written so far (loop.trace.rows) is 0: 1; not: 0; -1 with an error set. */
static int no_rows(const Stepper* s, PyObject* loop) {
  PyObject* trace = PyObject_GetAttr(loop, s->name_trace);
  if (trace == NULL) return -1;
  PyObject* rows = PyObject_GetAttr(trace, s->name_rows);
  Py_DECREF(trace);
  if (rows == NULL) return -1;
  const int zero = PyObject_Not(rows);
  Py_DECREF(rows);
  return zero;
}

/* servo_command.send_second for each end's stage, in its order: ctrl[pan] = ctrl[pan_i] =
   second[0], then ctrl[tilt] = ctrl[tilt_i] = second[1] (each as numpy's float64 of it); 0 with
   an error set. */
static int send_seconds(const Stepper* s) {
  double* ctrl = s->d->ctrl;
  for (int e = 0; e < s->n_ends; e++) {
    PyObject* second = PyObject_GetAttr(s->stage[e], s->name_second);
    if (second == NULL) return 0;
    double value[2];
    for (int a = 0; a < 2; a++) {
      PyObject* item = PySequence_GetItem(second, a);
      if (item == NULL) {
        Py_DECREF(second);
        return 0;
      }
      value[a] = PyFloat_AsDouble(item);
      Py_DECREF(item);
      if (value[a] == -1.0 && PyErr_Occurred()) {
        Py_DECREF(second);
        return 0;
      }
      ctrl[s->act[e][2 * a]] = value[a];
      ctrl[s->act[e][2 * a + 1]] = value[a];
    }
    Py_DECREF(second);
  }
  return 1;
}

/* The period's physics steps 1 to steps after its tick, as ClosedLoop.step_between_ticks
   takes them: the steps up to switch_step, the second Goal Velocities (ClosedLoop
   ._send_second: none when loop.trace.rows is 0 or check_error and loop.error is set), the
   rest; 0 with an error set. */
static int rest_of_period(const Stepper* s, PyObject* loop, int check_error) {
  int start = 1;
  const int stop = s->steps, at = s->switch_step;
  if (start <= at && at < stop) { /* step_between_ticks: the second Goal Velocities */
    if (at > start && !physics(s, s->step, at - start)) return 0;
    int skip = no_rows(s, loop);
    if (skip < 0) return 0;
    if (!skip && check_error) {
      PyObject* error = PyObject_GetAttr(loop, s->name_error);
      if (error == NULL) return 0;
      skip = error != Py_None;
      Py_DECREF(error);
    }
    if (!skip && !send_seconds(s)) return 0;
    start = at;
  }
  return stop > start ? physics(s, s->step, stop - start) : 1;
}

/* ClosedLoop.step_tick: mj_step1, tick(), mj_step2; 0 with an error set (an exception from
   tick() at once, mj_step2 not done). */
static int tick_step(const Stepper* s, PyObject* tick) {
  if (!physics(s, s->step1, 1)) return 0;
  PyObject* got = PyObject_CallNoArgs(tick);
  if (got == NULL) return 0;
  Py_DECREF(got);
  return physics(s, s->step2, 1);
}

static const Stepper* stepper_args(PyObject* const* args, Py_ssize_t nargs, const char* name) {
  if (nargs != 3) {
    PyErr_Format(PyExc_TypeError, "_tick.%s: expected 3 arguments, got %zd", name, nargs);
    return NULL;
  }
  return (const Stepper*)PyCapsule_GetPointer(args[0], STEPPER_CAPSULE);
}

PyObject* uwoc_step_period(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  (void)self;
  const Stepper* s = stepper_args(args, nargs, "step_period");
  if (s == NULL) return NULL;
  PyObject *tick = args[1], *loop = args[2];
  if (!tick_step(s, tick)) return NULL;
  PyObject* error = PyObject_GetAttr(loop, s->name_error);
  if (error == NULL) return NULL;
  const int failed = error != Py_None;
  Py_DECREF(error);
  if (failed) Py_RETURN_FALSE;
  /* loop.error is None: checked above, and nothing Python ran since */
  if (!rest_of_period(s, loop, 0)) return NULL;
  Py_RETURN_TRUE;
}

PyObject* uwoc_step_across(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  (void)self;
  const Stepper* s = stepper_args(args, nargs, "step_across");
  if (s == NULL) return NULL;
  if (!rest_of_period(s, args[2], 1) || !tick_step(s, args[1])) return NULL;
  Py_RETURN_NONE;
}

/* What tick_module.c's loop_tick reads of an mjData (data._address) each tick: its time,
   a warning's count, its bodies' positions (nbody x 3), and how many warnings MuJoCo
   counts; the mjData of the headers this file was compiled against (mujoco_version). */
double uwoc_data_time(uintptr_t address) { return ((const mjData*)address)->time; }

int uwoc_data_warning(uintptr_t address, int i) {
  return ((const mjData*)address)->warning[i].number;
}

const double* uwoc_data_xpos(uintptr_t address) { return ((const mjData*)address)->xpos; }

int uwoc_n_warning(void) { return mjNWARNING; }
