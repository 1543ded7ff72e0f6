/*
  The Python module uwoc_mj.sim._tick: the closed loop's per-tick helpers, built by the
  package's own build (setup.py, `pip install .` or `python setup.py build_ext --inplace`).
  uwoc_mj/sim/tick_native.py is the Python side, with the Python reference of each.

  - plan(block, n_axes, r_0, r_1, encoder_0, encoder_1, joint_0, joint_1): the servo command
    stage's tick (servo_command.c) on one float64 array holding its numbers, coefficients and
    state (ServoCommand's layout); returns (c1_0, c2_0, c1_1, c2_1), or None when the
    Python reference must compute this tick (a non-finite value met a rounding).
  - first(ctrl, block, pan, pan_i, tilt, tilt_i, encoder_0, encoder_1, joint_0, joint_1):
    servo_command.send_first on two axes: plan's tick on the rates in ctrl[pan] and
    ctrl[tilt] (what gimbal.send wrote), its first Goal Velocities into both actuators of each
    axis; returns plan's four numbers, or None (ctrl and the stage untouched) when the Python
    reference must compute this tick.
  - put(row, index, values): row[index[i]] = float(values[i]) for each i, into a float64
    array (a trace row), in one call.
  - send(ctrl, gaps, half_gap, period, backlash, ids, rate_0, rate_1, scan_0, scan_1, two):
    sim/gimbal.send (the backlash's play operator, Servo.output_rate) into MjData's ctrl.
  - eq6(...), encoder(...): sim/end.eq6_rates (a servo that does not compensate) and
    End.encoder_rad; eq6_compensated(...): eq6_rates for a servo that compensates
    (Servo.compensated), its model of the gap and its residuals updated in place.
  - attitude(row, columns, quat, omega): trace.write_attitude from MjData's views (a free
    joint's quaternion and angular velocity), CPython's math.atan2 written out.
  - bubbles(out, release, offset, lateral, origin, current, rise, top, t): one plume's live
    bubbles at time t (sim/occluders.py, Occluders._bubbles_python's numpy, the same
    operations): their centres into the first rows of out (n x 3); returns n.
  - sway(pos, vel, wrench, xfrc, terms, t): the sway drift's period on the default hull
    (motion/drift.py SwayDrift.apply with motion/vehicles.py IdealPilot: sway_reference and
    IdealPilot.track, the same operations in the same order): the tracking force into
    wrench[:3], then wrench (6) into xfrc (6); terms = SwayDrift.ideal_terms().
  - waves(pos, wind, wrench, xfrc, terms, t): the waves drift's period on the default hull
    (motion/drift.py WavesDrift.apply with IdealPilot: wave_velocity_xyz at the hull, the
    same operations in the same order, CPython's math functions being the C library's):
    the current plus the orbital velocity into wind (MuJoCo's medium velocity, 3), the
    zero force into wrench[:3] and wrench (6) into xfrc (6); returns True, or False with
    nothing written when a velocity is not finite (CPython's math may raise: the Python
    reference computes that period); terms = WavesDrift.ideal_terms().
  - path(pos, vel, wrench, xfrc, terms, polyline, t): the path drift's period on the default
    hull (motion/drift.py PathDrift.apply with IdealPilot: PolylinePath.at and
    IdealPilot.track, the same operations in the same order, CPython's float remainder and
    bisect_right written out); terms and polyline = PathDrift.ideal_terms().
  - steer(ctrl, gaps, half_gap, period, backlash, ids, rate_0, rate_1, scan_0, scan_1, two,
    block, encoder_0, encoder_1, qvel, pan_dof, tilt_dof, row, index, x_hat, u, psi_deg,
    nis, updated, searching, state, to_rad_s, angles): the end's tick after its supervisor
    (sim/end.py End._steer): send (its first 11 arguments), the joints' rates from qvel,
    first on them (block, the encoder's angles; ids' first four the actuators), then
    trace.pointing_values with the state and the angles (None, or the gimbal's two joint
    angles) into row[index]; returns first's four numbers, or None when first leaves the
    tick to the Python reference (send done, nothing else written).
  - steer_whole(end, bound, k, row, meas, view_v): End._steer whole (sim/end.py) on the
    paths its Python reference takes (the supervisor's compiled period or its tick, command
    and scan), the reference's steps in its order, steer above at its end; bound: what
    holds for the run (End._bind_whole). Returns None.
  - row_checked(row, index, huge, last, limit, k): ClosedLoop._check_row on a row that
    passes it (its next last row), None where the reference must judge it;
    waterline(surface, rows, hulls, downs, heights, bare): Waterline.tick's steady period
    (True: nothing to do), False where the reference must scale or stop.
  - thrust(block, quat2mat, subquat, integral, rot, error, quat, start_quat, pos, vel, omega,
    userdata, offset, p_ref, v_ref, a_ref, holding): motion/vehicles.py ThrusterPilot's
    period, its track (p_ref, v_ref, a_ref; p_ref None: not tracking), hold_attitude
    (holding) and finish's trim and Allocation.apply, the same operations in the same order
    (sum() as a left-to-right sum from 0), with MuJoCo's own mju_quat2Mat and mju_subQuat
    (their addresses) into rot and error; the hull's body-frame thrust wrench into
    userdata[offset:offset + 6], the six integrals updated in their list; returns the
    thrusters' forces as a list. block: ThrusterPilot.block()'s constants.
  - vehicle(block, quat2mat, subquat, integral, rot, error, quat, start_quat, pos, vel,
    omega, userdata, base, allocation, wrench, xfrc, wind, mode, terms, water, holding, t): a
    thruster vehicle's whole period at t, thrust's arguments (the hull's slot at base) then
    the hull's: mode 0 Station.apply (terms: the start position), 1 SwayDrift.apply (terms:
    start x, y, z, amplitude x, y, z, period), 2 WavesDrift.apply (terms: height, period,
    heading (deg), k, depth, current x, y, z: wave_velocity_xyz at the hull plus the current
    into wind), each with its ThrusterPilot (motion/vehicles.py: the reference as track,
    hold_attitude (holding) and finish compute it), the drift's zero force into wrench[:3]
    and wrench into xfrc (modes 1 and 2; None in mode 0), then write_water: t and water (the
    uniform water's velocity and acceleration, and the waves' six parameters when it has 12)
    into the slot; the thrusters' forces into allocation.forces, the integrals in their list.
    The same operations in the same order. True, or False with nothing written when a wave
    velocity is not finite (the reference then computes the period).
  - hold(array, writable): the array's float64 buffer acquired once, a capsule every array
    argument above takes in the array's place (../py_buffer.h): no acquisition a call.
  - rows(trace): a whole trace (a C-contiguous float64 array, rows x columns) held once for
    writing, as a row cursor: a held buffer (../py_buffer.h) that every row argument above
    takes in the row's place, on the row seek(cursor, k) last moved it to (row 0 at first).
  - take(row, index): [row[index[0]], row[index[1]], ...] as Python floats (a row, or a
    cursor on one): numpy's row.take(index).tolist() for a tuple of ints.
  - stepper_bind(...), step_period(handle, tick, loop): a whole control period's physics
    with the tick, MuJoCo's own mj_step1, mj_step2 and mj_step called from C (stepper.c);
    step_across(handle, tick, loop): the rest of a period, then the next tick's step (the
    Gymnasium task's step, stepper.c);
    mujoco_version: mjVERSION_HEADER of the MuJoCo headers stepper.c was compiled against;
    version: UWOC_TICK_VERSION, the functions above and their arguments (tick_native.py's
    VERSION, checked once when the module loads).
*/
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <string.h>
#include "../py_buffer.h"
#include "../py_math.h"

/* This module's functions and their arguments: raised with each one added or changed, so
   that a module built from an older tick_module.c is not loaded (tick_native.py's VERSION
   must be the same). */
#define UWOC_TICK_VERSION 5

int uwoc_servo_layout(void);
int uwoc_servo_n_params(void);
int uwoc_servo_plan(const double* p, const double* coef, double* state, int n_axes,
                    const double* rate_rad_s, const double* encoder_rad,
                    const double* joint_rad_s, double* out);

double uwoc_servo_units(double unit_deg, double max_units, double wanted_deg);

/* stepper.c: a whole control period's physics in one call. */
PyObject* uwoc_stepper_bind(PyObject* self, PyObject* const* args, Py_ssize_t nargs);
PyObject* uwoc_step_period(PyObject* self, PyObject* const* args, Py_ssize_t nargs);
PyObject* uwoc_step_across(PyObject* self, PyObject* const* args, Py_ssize_t nargs);
int uwoc_stepper_mujoco_version(void);

/* A writable C-contiguous float64 buffer of at least `need` doubles (need < 0: any). */
static int doubles(PyObject* obj, Py_buffer* view, Py_ssize_t need, const char* name) {
  const int got = uwoc_float64(obj, view, 1);
  if (got == 0) return 0;
  if (got < 0 || (need >= 0 && view->len < need * (Py_ssize_t)sizeof(double))) {
    if (got > 0) PyBuffer_Release(view);
    PyErr_Format(PyExc_ValueError, "_tick.%s: expected a writable float64 array%s", name,
                 need >= 0 ? " of the stage's size" : "");
    return 0;
  }
  return 1;
}

static int as_double(PyObject* v, double* out) {
  *out = PyFloat_CheckExact(v) ? PyFloat_AS_DOUBLE(v) : PyFloat_AsDouble(v);
  return !(*out == -1.0 && PyErr_Occurred());
}

/* A tuple (or, list_ set, a list) of the count floats in v: Py_BuildValue's "(d...d)" and
   "[d...d]" without its format parsed each call. */
static PyObject* float_tuple(const double* v, int count, int list_) {
  PyObject* result = list_ ? PyList_New(count) : PyTuple_New(count);
  if (result == NULL) return NULL;
  for (int k = 0; k < count; k++) {
    PyObject* item = PyFloat_FromDouble(v[k]);
    if (item == NULL) {
      Py_DECREF(result);
      return NULL;
    }
    if (list_) {
      PyList_SET_ITEM(result, k, item);
    } else {
      PyTuple_SET_ITEM(result, k, item);
    }
  }
  return result;
}

static PyObject* plan(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 8) {
    PyErr_Format(PyExc_TypeError, "_tick.plan: expected 8 arguments, got %zd", nargs);
    return NULL;
  }
  const long n = PyLong_AsLong(args[1]);
  if (n == -1 && PyErr_Occurred()) return NULL;
  if (n < 1 || n > 2) {
    PyErr_SetString(PyExc_ValueError, "_tick.plan: expected 1 or 2 axes");
    return NULL;
  }
  double x[6];
  for (int i = 0; i < 6; i++)
    if (!as_double(args[2 + i], &x[i])) return NULL;
  const double rate[2] = {x[0], x[1]}, encoder[2] = {x[2], x[3]}, joint[2] = {x[4], x[5]};
  const int n_params = uwoc_servo_n_params();
  Py_buffer view;
  if (!doubles(args[0], &view, n_params + 21 * n, "plan")) return NULL;
  double* block = (double*)view.buf;
  double out[4] = {0.0, 0.0, 0.0, 0.0};
  const int fallback = uwoc_servo_plan(block, block + n_params, block + n_params + 17 * n,
                                       (int)n, rate, encoder, joint, out);
  PyBuffer_Release(&view);
  if (fallback) Py_RETURN_NONE;
  return float_tuple(out, 4, 0);
}

static PyObject* first(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 10) {
    PyErr_Format(PyExc_TypeError, "_tick.first: expected 10 arguments, got %zd", nargs);
    return NULL;
  }
  Py_ssize_t at[4];
  for (int i = 0; i < 4; i++) {
    at[i] = PyLong_AsSsize_t(args[2 + i]);
    if (at[i] == -1 && PyErr_Occurred()) return NULL;
  }
  double x[4];
  for (int i = 0; i < 4; i++)
    if (!as_double(args[6 + i], &x[i])) return NULL;
  Py_buffer ctrl_view;
  if (!doubles(args[0], &ctrl_view, -1, "first")) return NULL;
  const Py_ssize_t length = ctrl_view.len / (Py_ssize_t)sizeof(double);
  for (int i = 0; i < 4; i++)
    if (at[i] < 0 || at[i] >= length) {
      PyBuffer_Release(&ctrl_view);
      PyErr_SetString(PyExc_IndexError, "_tick.first: an actuator outside ctrl");
      return NULL;
    }
  const int n_params = uwoc_servo_n_params();
  Py_buffer view;
  if (!doubles(args[1], &view, n_params + 21 * 2, "first")) {
    PyBuffer_Release(&ctrl_view);
    return NULL;
  }
  double* ctrl = (double*)ctrl_view.buf;
  double* block = (double*)view.buf;
  const double rate[2] = {ctrl[at[0]], ctrl[at[2]]};
  const double encoder[2] = {x[0], x[1]}, joint[2] = {x[2], x[3]};
  double out[4] = {0.0, 0.0, 0.0, 0.0};
  const int fallback = uwoc_servo_plan(block, block + n_params, block + n_params + 17 * 2, 2,
                                       rate, encoder, joint, out);
  PyBuffer_Release(&view);
  if (!fallback) {
    ctrl[at[0]] = ctrl[at[1]] = out[0];
    ctrl[at[2]] = ctrl[at[3]] = out[2];
  }
  PyBuffer_Release(&ctrl_view);
  if (fallback) Py_RETURN_NONE;
  return float_tuple(out, 4, 0);
}

static PyObject* put(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 3) {
    PyErr_Format(PyExc_TypeError, "_tick.put: expected 3 arguments, got %zd", nargs);
    return NULL;
  }
  PyObject* index = args[1];
  PyObject* values = PySequence_Fast(args[2], "_tick.put: values must be a sequence");
  if (values == NULL) return NULL;
  if (!PyTuple_CheckExact(index)) {
    Py_DECREF(values);
    PyErr_SetString(PyExc_TypeError, "_tick.put: index must be a tuple of ints");
    return NULL;
  }
  const Py_ssize_t count = PyTuple_GET_SIZE(index);
  if (PySequence_Fast_GET_SIZE(values) != count) {
    Py_DECREF(values);
    PyErr_Format(PyExc_ValueError, "_tick.put: %zd indices, %zd values", count,
                 PySequence_Fast_GET_SIZE(values));
    return NULL;
  }
  Py_buffer view;
  if (!doubles(args[0], &view, -1, "put")) {
    Py_DECREF(values);
    return NULL;
  }
  double* row = (double*)view.buf;
  const Py_ssize_t length = view.len / (Py_ssize_t)sizeof(double);
  PyObject** items = PySequence_Fast_ITEMS(values);
  int ok = 1;
  for (Py_ssize_t i = 0; i < count && ok; i++) {
    const Py_ssize_t at = PyLong_AsSsize_t(PyTuple_GET_ITEM(index, i));
    double v;
    if (at == -1 && PyErr_Occurred()) {
      ok = 0;
    } else if (at < 0 || at >= length) {
      PyErr_Format(PyExc_IndexError, "_tick.put: index %zd outside a row of %zd", at, length);
      ok = 0;
    } else if (!as_double(items[i], &v)) {
      ok = 0;
    } else {
      row[at] = v;
    }
  }
  PyBuffer_Release(&view);
  Py_DECREF(values);
  if (!ok) return NULL;
  Py_RETURN_NONE;
}


/* Python's max(-1.0, min(1.0, v)). */
static double py_clip_unit(double v) {
  const double low = v < 1.0 ? v : 1.0;  /* min(1.0, v): 1.0 unless v < 1.0 (nan: 1.0) */
  return low > -1.0 ? low : -1.0;        /* max(-1.0, low): -1.0 unless low > -1.0 */
}

/* attitude(row, columns, quat, omega): trace.write_attitude's roll, pitch, yaw (z-y-x Euler
   angles of the unit quaternion w, x, y, z) and body rates into row[columns[0..5]]. */
static PyObject* attitude(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 4) {
    PyErr_Format(PyExc_TypeError, "_tick.attitude: expected 4 arguments, got %zd", nargs);
    return NULL;
  }
  if (!PyTuple_CheckExact(args[1]) || PyTuple_GET_SIZE(args[1]) != 6) {
    PyErr_SetString(PyExc_TypeError, "_tick.attitude: columns must be a tuple of 6 ints");
    return NULL;
  }
  Py_buffer row, quat, omega;
  if (!doubles(args[0], &row, -1, "attitude")) return NULL;
  const int got_quat = uwoc_float64(args[2], &quat, 0);
  if (got_quat <= 0) {
    if (got_quat < 0)
      PyErr_SetString(PyExc_ValueError, "_tick.attitude: expected float64 (4,), (3,)");
    PyBuffer_Release(&row);
    return NULL;
  }
  const int got_omega = uwoc_float64(args[3], &omega, 0);
  if (got_omega <= 0) {
    if (got_omega < 0)
      PyErr_SetString(PyExc_ValueError, "_tick.attitude: expected float64 (4,), (3,)");
    PyBuffer_Release(&quat);
    PyBuffer_Release(&row);
    return NULL;
  }
  PyObject* result = NULL;
  const Py_ssize_t length = row.len / (Py_ssize_t)sizeof(double);
  Py_ssize_t at[6];
  int ok = quat.len == 4 * (Py_ssize_t)sizeof(double) && quat.itemsize == sizeof(double) &&
           omega.len == 3 * (Py_ssize_t)sizeof(double) && omega.itemsize == sizeof(double);
  if (!ok) PyErr_SetString(PyExc_ValueError, "_tick.attitude: expected float64 (4,), (3,)");
  for (int i = 0; i < 6 && ok; i++) {
    at[i] = PyLong_AsSsize_t(PyTuple_GET_ITEM(args[1], i));
    if (at[i] == -1 && PyErr_Occurred()) {
      ok = 0;
    } else if (at[i] < 0 || at[i] >= length) {
      PyErr_Format(PyExc_IndexError, "_tick.attitude: index %zd outside a row of %zd", at[i],
                   length);
      ok = 0;
    }
  }
  if (ok) {
    const double* q = (const double*)quat.buf;
    const double* w_b = (const double*)omega.buf;
    const double w = q[0], x = q[1], y = q[2], z = q[3];
    double* r = (double*)row.buf;
    r[at[0]] = py_atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y));
    r[at[1]] = asin(py_clip_unit(2.0 * (w * y - z * x)));
    r[at[2]] = py_atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z));
    r[at[3]] = w_b[0];
    r[at[4]] = w_b[1];
    r[at[5]] = w_b[2];
    result = Py_NewRef(Py_None);
  }
  PyBuffer_Release(&omega);
  PyBuffer_Release(&quat);
  PyBuffer_Release(&row);
  return result;
}

/* Replaces list[axis] with a new float v: 1, or 0 with the error set. */
static int set_float(PyObject* list, Py_ssize_t axis, double v) {
  PyObject* stored = PyFloat_FromDouble(v);
  if (stored == NULL) return 0;
  PyObject* old = PyList_GET_ITEM(list, axis);
  PyList_SET_ITEM(list, axis, stored);
  Py_DECREF(old);
  return 1;
}

/* Servo.output_rate for one axis: the gap list's item updated, the output's rate returned. */
static int output_rate(PyObject* gaps, Py_ssize_t axis, double h, double period, double rate,
                       double* out) {
  double gap;
  if (!as_double(PyList_GET_ITEM(gaps, axis), &gap)) return 0;
  double new_gap = gap + rate * period;
  new_gap = -h > new_gap ? -h : new_gap; /* max(x, -h) */
  new_gap = h < new_gap ? h : new_gap;   /* min(x, h) */
  const double taken = new_gap - gap;
  if (!set_float(gaps, axis, new_gap)) return 0;
  *out = taken == 0.0 ? rate : rate - taken / period;
  return 1;
}

/* send(ctrl, gaps, half_gap, period, backlash, ids, rate_0, rate_1, scan_0, scan_1, two):
   gimbal.send. ids: (pan, pan_i, tilt, tilt_i, scan_pan, scan_tilt); gaps: the servo's
   gap_rad list (updated when backlash); scan in deg, written in rad. */
static PyObject* send(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 11) {
    PyErr_Format(PyExc_TypeError, "_tick.send: expected 11 arguments, got %zd", nargs);
    return NULL;
  }
  PyObject *gaps = args[1], *ids = args[5];
  if (!PyList_CheckExact(gaps) || PyList_GET_SIZE(gaps) < 2 || !PyTuple_CheckExact(ids) ||
      PyTuple_GET_SIZE(ids) != 6) {
    PyErr_SetString(PyExc_TypeError, "_tick.send: expected a list of 2 gaps, 6 ids");
    return NULL;
  }
  double h, period, rate[2], scan[2];
  const int backlash = PyObject_IsTrue(args[4]), two = PyObject_IsTrue(args[10]);
  if (backlash < 0 || two < 0 || !as_double(args[2], &h) || !as_double(args[3], &period) ||
      !as_double(args[6], &rate[0]) || !as_double(args[7], &rate[1]) ||
      !as_double(args[8], &scan[0]) || !as_double(args[9], &scan[1]))
    return NULL;
  Py_ssize_t at[6];
  Py_buffer view;
  if (!doubles(args[0], &view, -1, "send")) return NULL;
  const Py_ssize_t length = view.len / (Py_ssize_t)sizeof(double);
  int ok = 1;
  for (int i = 0; i < 6 && ok; i++) {
    at[i] = PyLong_AsSsize_t(PyTuple_GET_ITEM(ids, i));
    if (at[i] == -1 && PyErr_Occurred()) {
      ok = 0;
    } else if (at[i] < 0 || at[i] >= length) {
      PyErr_Format(PyExc_IndexError, "_tick.send: id %zd outside ctrl of %zd", at[i], length);
      ok = 0;
    }
  }
  double out[2] = {rate[0], rate[1]};
  if (ok && backlash)
    ok = output_rate(gaps, 0, h, period, rate[0], &out[0]) &&
         output_rate(gaps, 1, h, period, rate[1], &out[1]);
  if (ok) {
    double* ctrl = (double*)view.buf;
    ctrl[at[0]] = out[0];
    ctrl[at[1]] = out[0];
    ctrl[at[2]] = out[1];
    ctrl[at[3]] = out[1];
    ctrl[at[4]] = scan[0] * (M_PI / 180.0); /* math.radians */
    ctrl[at[5]] = two ? scan[1] * (M_PI / 180.0) : 0.0;
  }
  PyBuffer_Release(&view);
  if (!ok) return NULL;
  Py_RETURN_NONE;
}

/* eq6(rate_deg, u_prev, quantised, unit_deg, max_units, unit_rad_s, limit_deg, to_rad_s):
   end.eq6_rates for a servo that does not compensate: rate_deg (a list of 2 floats, deg per
   period) updated in place; returns (rate_cmd, applied) as lists, applied holding u_prev's
   own items where eq. 6 left them, or None unless they are lists of floats (the reference
   then: it keeps numpy's scalars as they are). */
static PyObject* eq6(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 8) {
    PyErr_Format(PyExc_TypeError, "_tick.eq6: expected 8 arguments, got %zd", nargs);
    return NULL;
  }
  PyObject *rate_deg = args[0], *u_prev = args[1];
  if (!PyList_CheckExact(rate_deg) || PyList_GET_SIZE(rate_deg) != 2 ||
      !PyList_CheckExact(u_prev) || PyList_GET_SIZE(u_prev) < 1 ||
      PyList_GET_SIZE(u_prev) > 2)
    Py_RETURN_NONE;
  const Py_ssize_t n = PyList_GET_SIZE(u_prev);
  for (Py_ssize_t a = 0; a < n; a++)
    if (!PyFloat_CheckExact(PyList_GET_ITEM(rate_deg, a)) ||
        !PyFloat_CheckExact(PyList_GET_ITEM(u_prev, a)))
      Py_RETURN_NONE;
  const int quantised = PyObject_IsTrue(args[2]);
  double unit_deg, most, unit_rad_s, limit, to_rad_s;
  if (quantised < 0 || !as_double(args[3], &unit_deg) || !as_double(args[4], &most) ||
      !as_double(args[5], &unit_rad_s) || !as_double(args[6], &limit) ||
      !as_double(args[7], &to_rad_s))
    return NULL;
  double cmd[2] = {0.0, 0.0}, rate[2], applied[2];
  int changed[2] = {0, 0};
  for (Py_ssize_t a = 0; a < n; a++) {
    const double r = PyFloat_AS_DOUBLE(PyList_GET_ITEM(rate_deg, a));
    const double u = PyFloat_AS_DOUBLE(PyList_GET_ITEM(u_prev, a));
    double wanted = r + u;
    if (quantised) {
      const double units = uwoc_servo_units(unit_deg, most, wanted);
      const double sent = units * unit_deg;
      applied[a] = sent - r;
      changed[a] = 1;
      rate[a] = sent;
      cmd[a] = units * unit_rad_s;
      continue;
    }
    if (fabs(wanted) > limit) {
      const double clipped = copysign(limit, wanted);
      applied[a] = clipped - r;
      changed[a] = 1;
      wanted = clipped;
    }
    rate[a] = wanted;
    cmd[a] = wanted * to_rad_s;
  }
  PyObject* rate_cmd = float_tuple(cmd, 2, 1);
  PyObject* out = PyList_New(n);
  PyObject* stored[2] = {NULL, NULL};
  for (Py_ssize_t a = 0; a < n; a++) stored[a] = PyFloat_FromDouble(rate[a]);
  int ok = rate_cmd != NULL && out != NULL && stored[0] != NULL && (n < 2 || stored[1]);
  for (Py_ssize_t a = 0; a < n && ok; a++) {
    PyObject* item = changed[a] ? PyFloat_FromDouble(applied[a])
                                : Py_NewRef(PyList_GET_ITEM(u_prev, a));
    if (item == NULL) {
      ok = 0;
    } else {
      PyList_SET_ITEM(out, a, item);
    }
  }
  if (!ok) {
    Py_XDECREF(rate_cmd);
    Py_XDECREF(out);
    Py_XDECREF(stored[0]);
    Py_XDECREF(stored[1]);
    return NULL;
  }
  for (Py_ssize_t a = 0; a < n; a++) {
    PyObject* old = PyList_GET_ITEM(rate_deg, a);
    PyList_SET_ITEM(rate_deg, a, stored[a]);
    Py_DECREF(old);
  }
  PyObject* result = PyTuple_Pack(2, rate_cmd, out);
  Py_DECREF(rate_cmd);
  Py_DECREF(out);
  return result;
}

/* eq6_compensated(rate_deg, u_prev, model_gap, residual, quantised, unit_deg, max_units,
   unit_rad_s, limit_deg, half_gap, period): end.eq6_rates for a servo that compensates, with
   Servo.compensated per axis (model_gap and residual: the servo's model_gap_rad and
   residual_deg lists, updated in place as it updates them); rate_deg updated in place;
   returns (rate_cmd, applied) as lists, or None unless the four lists hold floats (the
   reference then). */
static PyObject* eq6_compensated(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 11) {
    PyErr_Format(PyExc_TypeError, "_tick.eq6_compensated: expected 11 arguments, got %zd",
                 nargs);
    return NULL;
  }
  PyObject *rate_deg = args[0], *u_prev = args[1], *gaps = args[2], *residual = args[3];
  if (!PyList_CheckExact(rate_deg) || PyList_GET_SIZE(rate_deg) != 2 ||
      !PyList_CheckExact(u_prev) || PyList_GET_SIZE(u_prev) < 1 ||
      PyList_GET_SIZE(u_prev) > 2 || !PyList_CheckExact(gaps) || PyList_GET_SIZE(gaps) != 2 ||
      !PyList_CheckExact(residual) || PyList_GET_SIZE(residual) != 2)
    Py_RETURN_NONE;
  const Py_ssize_t n = PyList_GET_SIZE(u_prev);
  for (Py_ssize_t a = 0; a < n; a++)
    if (!PyFloat_CheckExact(PyList_GET_ITEM(rate_deg, a)) ||
        !PyFloat_CheckExact(PyList_GET_ITEM(u_prev, a)) ||
        !PyFloat_CheckExact(PyList_GET_ITEM(gaps, a)) ||
        !PyFloat_CheckExact(PyList_GET_ITEM(residual, a)))
      Py_RETURN_NONE;
  const int quantised = PyObject_IsTrue(args[4]);
  double unit_deg, most, unit_rad_s, limit_deg, h, period;
  if (quantised < 0 || !as_double(args[5], &unit_deg) || !as_double(args[6], &most) ||
      !as_double(args[7], &unit_rad_s) || !as_double(args[8], &limit_deg) ||
      !as_double(args[9], &h) || !as_double(args[10], &period))
    return NULL;
  const double limit = quantised ? most * unit_deg : limit_deg;
  double cmd[2] = {0.0, 0.0};
  PyObject* out = PyList_New(n);
  if (out == NULL) return NULL;
  for (Py_ssize_t a = 0; a < n; a++) {
    const double r = PyFloat_AS_DOUBLE(PyList_GET_ITEM(rate_deg, a));
    double wanted = r + PyFloat_AS_DOUBLE(PyList_GET_ITEM(u_prev, a));
    if (fabs(wanted) > limit) wanted = copysign(limit, wanted);
    PyObject* applied = PyFloat_FromDouble(wanted - r);
    if (applied == NULL || !set_float(rate_deg, a, wanted)) {
      Py_XDECREF(applied);
      Py_DECREF(out);
      return NULL;
    }
    PyList_SET_ITEM(out, a, applied);
    /* Servo.compensated(a, wanted) */
    const double g = PyFloat_AS_DOUBLE(PyList_GET_ITEM(gaps, a));
    double travel = wanted * (M_PI / 180.0); /* math.radians */
    if (h != 0.0 && travel > 0.0) {
      travel += h - g;
    } else if (h != 0.0 && travel < 0.0) {
      travel -= h + g;
    }
    const double motor_deg = travel * (180.0 / M_PI); /* math.degrees */
    double rate;
    if (quantised) {
      const double total = motor_deg + PyFloat_AS_DOUBLE(PyList_GET_ITEM(residual, a));
      const double units = uwoc_servo_units(unit_deg, most, total);
      const double sent_deg = units * unit_deg;
      if (!set_float(residual, a, fabs(units) < most ? total - sent_deg : 0.0)) {
        Py_DECREF(out);
        return NULL;
      }
      rate = units * unit_rad_s;
    } else {
      rate = motor_deg * M_PI / 180.0 / period;
    }
    if (h != 0.0) {
      double gap = g + rate * period;
      gap = -h > gap ? -h : gap; /* max(x, -h) */
      gap = h < gap ? h : gap;   /* min(x, h) */
      if (!set_float(gaps, a, gap)) {
        Py_DECREF(out);
        return NULL;
      }
    }
    cmd[a] = rate;
  }
  PyObject* rate_cmd = float_tuple(cmd, 2, 1);
  if (rate_cmd == NULL) {
    Py_DECREF(out);
    return NULL;
  }
  PyObject* result = PyTuple_Pack(2, rate_cmd, out);
  Py_DECREF(rate_cmd);
  Py_DECREF(out);
  return result;
}

/* encoder(qpos, pan, tilt, count): End.encoder_rad, both angles in whole counts of ``count``
   (Servo.encoder_rad; count 0: exact). */
static PyObject* encoder(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 4) {
    PyErr_Format(PyExc_TypeError, "_tick.encoder: expected 4 arguments, got %zd", nargs);
    return NULL;
  }
  const Py_ssize_t pan = PyLong_AsSsize_t(args[1]), tilt = PyLong_AsSsize_t(args[2]);
  double c;
  if (((pan == -1 || tilt == -1) && PyErr_Occurred()) || !as_double(args[3], &c)) return NULL;
  Py_buffer view;
  const int got = uwoc_float64(args[0], &view, 0);
  if (got <= 0) {
    if (got < 0) PyErr_SetString(PyExc_ValueError, "_tick.encoder: expected a float64 qpos");
    return NULL;
  }
  const Py_ssize_t length = view.len / (Py_ssize_t)sizeof(double);
  if (pan < 0 || tilt < 0 || pan >= length || tilt >= length) {
    PyBuffer_Release(&view);
    PyErr_SetString(PyExc_IndexError, "_tick.encoder: a joint outside qpos");
    return NULL;
  }
  double angle[2] = {((double*)view.buf)[pan], ((double*)view.buf)[tilt]};
  PyBuffer_Release(&view);
  for (int i = 0; i < 2; i++)  /* math.floor's int has no negative zero */
    if (c != 0.0 && isfinite(angle[i])) angle[i] = (floor(angle[i] / c + 0.5) + 0.0) * c;
  return float_tuple(angle, 2, 0);
}

/* bubbles(out, release, offset, lateral, origin, current, rise, top, t): release (m,) the
   plume's sorted release times, offset and lateral (m, 2), origin and current (3,), out at
   least (m, 3). The bubbles released by t (release <= t) whose height has not reached top
   are the live ones: their centres go into out's first rows, in release order. */
static PyObject* bubbles(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 9) {
    PyErr_Format(PyExc_TypeError, "_tick.bubbles: expected 9 arguments, got %zd", nargs);
    return NULL;
  }
  double rise, top, t;
  if (!as_double(args[6], &rise) || !as_double(args[7], &top) || !as_double(args[8], &t))
    return NULL;
  Py_buffer v[6];
  Py_ssize_t n[6];
  int got = 0;
  for (; got < 6; got++) {
    const int ok = uwoc_float64(args[got], &v[got], got == 0);
    if (ok <= 0) {
      if (ok < 0) PyErr_SetString(PyExc_ValueError, "_tick.bubbles: expected float64 arrays");
      break;
    }
    n[got] = v[got].len / (Py_ssize_t)sizeof(double);
  }
  PyObject* result = NULL;
  if (got == 6) {
    const Py_ssize_t m = n[1];
    if (n[0] < 3 * m || n[2] != 2 * m || n[3] != 2 * m || n[4] < 3 || n[5] < 3) {
      PyErr_SetString(PyExc_ValueError, "_tick.bubbles: expected out (m, 3), release (m,), "
                      "offset and lateral (m, 2), origin and current (3,)");
    } else {
      double* out = v[0].buf;
      const double *release = v[1].buf, *offset = v[2].buf, *lateral = v[3].buf;
      const double *origin = v[4].buf, *current = v[5].buf;
      /* numpy's searchsorted(release, t, side="right"): the count of release <= t */
      Py_ssize_t lo = 0, hi = m;
      while (lo < hi) {
        const Py_ssize_t mid = lo + (hi - lo) / 2;
        if (t < release[mid]) hi = mid; else lo = mid + 1;
      }
      const Py_ssize_t released = lo;
      Py_ssize_t first = 0;  /* those at the surface: count_nonzero(z >= top) */
      for (Py_ssize_t i = 0; i < released; i++)
        if (origin[2] + rise * (t - release[i]) >= top) first++;
      Py_ssize_t row = 0;
      for (Py_ssize_t i = first; i < released; i++, row++) {
        const double age = t - release[i];
        const double z = origin[2] + rise * age;
        double* c = out + 3 * row;
        c[0] = (origin[0] + offset[2 * i]) + (lateral[2 * i] + current[0]) * age;
        c[1] = (origin[1] + offset[2 * i + 1]) + (lateral[2 * i + 1] + current[1]) * age;
        c[2] = z + current[2] * age;
      }
      result = PyLong_FromSsize_t(row);
    }
  }
  for (int i = 0; i < got; i++) PyBuffer_Release(&v[i]);
  return result;
}

/* motion/drift.py's sway_reference at t: terms (x0, y0, z0, a_x, a_y, a_z, period_s), the
   same operations in the same order. */
static void sway_reference(const double* p, double t, double* pr, double* vr, double* ar) {
  const double *p0 = p, *a = p + 3;
  const double omega = 2.0 * M_PI / p[6];
  const double s = sin(omega * t), co = cos(omega * t);
  for (int i = 0; i < 3; i++) {
    pr[i] = p0[i] + a[i] * s;
    vr[i] = a[i] * omega * co;
    ar[i] = -a[i] * omega * omega * s;
  }
}

/* motion/drift.py's wave_velocity_xyz at the point pos and t into u: terms (height, wave
   period, direction (deg), k, depth), the same operations in the same order, CPython's math
   functions being the C library's. 1 when all three are finite (else CPython's math may
   raise: the caller leaves the period to the reference). */
static int wave_velocity(const double* p, const double* pos, double t, double* u) {
  const double height = p[0], period = p[1], k = p[3], depth = p[4];
  const double omega = 2.0 * M_PI / period;
  const double heading = p[2] * (M_PI / 180.0); /* math.radians */
  const double along = cos(heading) * pos[0] + sin(heading) * pos[1];
  double z = pos[2];
  z = 0.0 > z ? 0.0 : z;
  z = depth < z ? depth : z;
  const double phase = k * along - omega * t;
  const double amplitude = M_PI * height / period;
  double scale, cosh_kz, sinh_kz;
  if (k * depth < 700.0) { /* drift.py's _SINH_SAFE */
    scale = amplitude / sinh(k * depth);
    cosh_kz = cosh(k * z);
    sinh_kz = sinh(k * z);
  } else {
    scale = amplitude * 2.0 / (1.0 - exp(-2.0 * k * depth));
    const double below = k * (z - depth);
    cosh_kz = 0.5 * (exp(below) + exp(below - 2.0 * k * z));
    sinh_kz = 0.5 * (exp(below) - exp(below - 2.0 * k * z));
  }
  const double horizontal = scale * cosh_kz * cos(phase);
  u[0] = horizontal * cos(heading);
  u[1] = horizontal * sin(heading);
  u[2] = scale * sinh_kz * sin(phase);
  return isfinite(u[0]) && isfinite(u[1]) && isfinite(u[2]);
}

/* A drift stage's arguments (pos, vel or wind, wrench, xfrc, terms, t): its n_terms terms
   into p, t, and its four arrays into v, float64 of at least 3, 3, 6 and 6 doubles, writable
   from writable_from on. 1 with the four acquired (the caller releases them); 0 with the
   error set (sizes: the arrays' names and lengths) and none held. */
static int drift_args(PyObject* const* args, Py_ssize_t nargs, const char* name, int n_terms,
                      double* p, double* t, Py_buffer* v, int writable_from,
                      const char* sizes) {
  static const Py_ssize_t least[4] = {3, 3, 6, 6};
  if (nargs != 6) {
    PyErr_Format(PyExc_TypeError, "_tick.%s: expected 6 arguments, got %zd", name, nargs);
    return 0;
  }
  if (!as_double(args[5], t)) return 0;
  if (!PyTuple_CheckExact(args[4]) || PyTuple_GET_SIZE(args[4]) != n_terms) {
    PyErr_Format(PyExc_TypeError, "_tick.%s: terms must be a tuple of %d floats", name,
                 n_terms);
    return 0;
  }
  for (int i = 0; i < n_terms; i++)
    if (!as_double(PyTuple_GET_ITEM(args[4], i), &p[i])) return 0;
  int got = 0;
  for (; got < 4; got++) {
    const int ok = uwoc_float64(args[got], &v[got], got >= writable_from);
    if (ok <= 0) {
      if (ok < 0) PyErr_Format(PyExc_ValueError, "_tick.%s: expected float64 arrays", name);
      break;
    }
    if (v[got].len < least[got] * (Py_ssize_t)sizeof(double)) {
      PyBuffer_Release(&v[got]);
      PyErr_Format(PyExc_ValueError, "_tick.%s: expected %s", name, sizes);
      break;
    }
  }
  if (got == 4) return 1;
  for (int i = 0; i < got; i++) PyBuffer_Release(&v[i]);
  return 0;
}

/* sway(pos, vel, wrench, xfrc, terms, t): pos and vel the hull's (3,) views, wrench and xfrc
   (6,); terms (x0, y0, z0, a_x, a_y, a_z, period_s, mass, stiffness, damping, limit). */
static PyObject* sway(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  double t, p[11];
  Py_buffer v[4];
  if (!drift_args(args, nargs, "sway", 11, p, &t, v, 2,
                  "pos and vel of 3, wrench and xfrc of 6"))
    return NULL;
  {
    const double *pos = v[0].buf, *vel = v[1].buf;
    double *wrench = v[2].buf, *xfrc = v[3].buf;
    const double mass = p[7], k = p[8], c = p[9], limit = p[10], low = -limit;
    double p_ref[3], v_ref[3], a_ref[3];
    sway_reference(p, t, p_ref, v_ref, a_ref);
    for (int i = 0; i < 3; i++) {
      /* IdealPilot.track: min(limit, max(-limit, f)) as its conditionals */
      double f = mass * a_ref[i] + k * (p_ref[i] - pos[i]) + c * (v_ref[i] - vel[i]);
      f = f > low ? f : low;
      wrench[i] = f < limit ? f : limit;
    }
    for (int i = 0; i < 6; i++) xfrc[i] = wrench[i];
  }
  for (int i = 0; i < 4; i++) PyBuffer_Release(&v[i]);
  Py_RETURN_NONE;
}

/* path(pos, vel, wrench, xfrc, terms, polyline, t): pos and vel the hull's (3,) views, wrench
   and xfrc (6,); terms (speed, loop (1.0 or 0.0), total length, mass, stiffness, damping,
   limit); polyline (n, 8), per segment its start point (3), unit direction (3), the distance
   along the path where it starts and where it ends (motion/drift.py PolylinePath). */
static PyObject* path(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 7) {
    PyErr_Format(PyExc_TypeError, "_tick.path: expected 7 arguments, got %zd", nargs);
    return NULL;
  }
  Py_buffer line;
  const int ok = uwoc_float64(args[5], &line, 0);
  if (ok <= 0) {
    if (ok < 0) PyErr_SetString(PyExc_ValueError, "_tick.path: expected float64 arrays");
    return NULL;
  }
  const Py_ssize_t n = line.len / (Py_ssize_t)(8 * sizeof(double));
  if (n < 1 || line.len != n * 8 * (Py_ssize_t)sizeof(double)) {
    PyBuffer_Release(&line);
    PyErr_SetString(PyExc_ValueError, "_tick.path: expected a polyline of (n, 8), n >= 1");
    return NULL;
  }
  PyObject* const drift[6] = {args[0], args[1], args[2], args[3], args[4], args[6]};
  double t, p[7];
  Py_buffer v[4];
  if (!drift_args(drift, 6, "path", 7, p, &t, v, 2, "pos and vel of 3, wrench and xfrc of 6")) {
    PyBuffer_Release(&line);
    return NULL;
  }
  {
    const double *pos = v[0].buf, *vel = v[1].buf, *seg = line.buf;
    double *wrench = v[2].buf, *xfrc = v[3].buf;
    const double speed = p[0], total = p[2], mass = p[3], k = p[4], c = p[5], limit = p[6];
    const double low = -limit;
    const int loop = p[1] != 0.0;
    /* PolylinePath.at: travelled % total (CPython's float remainder) or min(travelled, total) */
    double travelled = speed * t;
    if (loop) {
      double mod = fmod(travelled, total);
      if (mod != 0.0) {
        if ((total < 0.0) != (mod < 0.0)) mod += total;
      } else {
        mod = copysign(0.0, total);
      }
      travelled = mod;
    } else {
      travelled = total < travelled ? total : travelled;
    }
    /* bisect.bisect_right on the segments' ends, then min(i, n - 1) */
    Py_ssize_t lo = 0, hi = n;
    while (lo < hi) {
      const Py_ssize_t mid = (lo + hi) / 2;
      if (travelled < seg[8 * mid + 7]) hi = mid; else lo = mid + 1;
    }
    const double* s = seg + 8 * (lo < n - 1 ? lo : n - 1);
    const double moving = (loop || travelled < total) ? 1.0 : 0.0;
    const double along = travelled - s[6];
    for (int i = 0; i < 3; i++) {
      const double p_ref = s[i] + s[3 + i] * along;
      const double v_ref = s[3 + i] * speed * moving;
      /* IdealPilot.track with a_ref = 0.0: min(limit, max(-limit, f)) as its conditionals */
      double f = mass * 0.0 + k * (p_ref - pos[i]) + c * (v_ref - vel[i]);
      f = f > low ? f : low;
      wrench[i] = f < limit ? f : limit;
    }
    for (int i = 0; i < 6; i++) xfrc[i] = wrench[i];
  }
  for (int i = 0; i < 4; i++) PyBuffer_Release(&v[i]);
  PyBuffer_Release(&line);
  Py_RETURN_NONE;
}

/* MuJoCo's mju_quat2Mat and mju_subQuat, called through their addresses in libmujoco. */
typedef void (*quat2mat_fn)(double* res, const double* quat);
typedef void (*subquat_fn)(double* res, const double* qa, const double* qb);

/* Three floats of a reference (a tuple, list or array of 3) into out. */
static int three(PyObject* seq, double* out) {
  PyObject* fast = PySequence_Fast(seq, "_tick.thrust: a reference must be a sequence");
  if (fast == NULL) return 0;
  int ok = PySequence_Fast_GET_SIZE(fast) == 3;
  if (!ok) PyErr_SetString(PyExc_ValueError, "_tick.thrust: a reference of 3 expected");
  PyObject** items = PySequence_Fast_ITEMS(fast);
  for (int i = 0; i < 3 && ok; i++) ok = as_double(items[i], &out[i]);
  Py_DECREF(fast);
  return ok;
}

/* The thruster period's nine arrays (block, rot, error, quat, start_quat, pos, vel, omega,
   userdata; rot, error and userdata writable) into v: 1 with all acquired (the caller
   releases them), 0 with the error set and none held. */
static int thrust_arrays(PyObject* const* arrays, Py_buffer* v, const char* name) {
  static const Py_ssize_t least[9] = {4, 9, 3, 4, 4, 3, 3, 3, 0};
  int got = 0;
  for (; got < 9; got++) {
    const int ok = uwoc_float64(arrays[got], &v[got], got == 1 || got == 2 || got == 8);
    if (ok <= 0) {
      if (ok < 0) PyErr_Format(PyExc_ValueError, "_tick.%s: expected float64 arrays", name);
      break;
    }
    if (v[got].len < least[got] * (Py_ssize_t)sizeof(double)) {
      PyBuffer_Release(&v[got]);
      PyErr_Format(PyExc_ValueError, "_tick.%s: an array too short", name);
      break;
    }
  }
  if (got == 9) return 1;
  for (int i = 0; i < got; i++) PyBuffer_Release(&v[i]);
  return 0;
}

/* The six integrals of their list into in: 1, or 0 with the error set. */
static int thrust_integrals(PyObject* integral, double* in, const char* name) {
  if (!PyList_CheckExact(integral) || PyList_GET_SIZE(integral) != 6) {
    PyErr_Format(PyExc_TypeError, "_tick.%s: the integrals must be a list of 6", name);
    return 0;
  }
  for (int i = 0; i < 6; i++)
    if (!as_double(PyList_GET_ITEM(integral, i), &in[i])) return 0;
  return 1;
}

/* MuJoCo's functions from their addresses (Python ints): 1, or 0 with the error set. */
static int thrust_functions(PyObject* q2m, PyObject* sq, quat2mat_fn* quat2mat,
                            subquat_fn* subquat, const char* name) {
  *quat2mat = (quat2mat_fn)PyLong_AsVoidPtr(q2m);
  *subquat = (subquat_fn)PyLong_AsVoidPtr(sq);
  if (*quat2mat == NULL || *subquat == NULL) {
    if (!PyErr_Occurred()) PyErr_Format(PyExc_ValueError, "_tick.%s: a null address", name);
    return 0;
  }
  return 1;
}

/* ThrusterPilot's track (pr, vr, ar; tracking), hold_attitude (holding) and finish's trim and
   Allocation.apply on thrust_arrays' v, the integrals in (updated): the body-frame thrust
   wrench into userdata[offset:offset + 6], the thrusters' forces into f (*n of them). 1, or 0
   with the error set (a block or userdata of another size) and nothing written. */
static int thrust_period(Py_buffer* v, quat2mat_fn quat2mat, subquat_fn subquat,
                         Py_ssize_t offset, double* in, int tracking, const double* pr,
                         const double* vr, const double* ar, int holding, double* f,
                         Py_ssize_t* n_out, const char* name) {
  const double* p = v[0].buf;
  const Py_ssize_t n = (Py_ssize_t)p[3];
  const Py_ssize_t size = 4 + 18 + 6 + 6 + 3 + 3 + 12 * n;
  if (n < 1 || n > 16 || v[0].len < size * (Py_ssize_t)sizeof(double) || offset < 0 ||
      v[8].len < (offset + 6) * (Py_ssize_t)sizeof(double)) {
    PyErr_Format(PyExc_ValueError, "_tick.%s: a block or userdata of another size", name);
    return 0;
  }
  const double period = p[0], buoyancy = p[1], max_n = p[2];
  const double *gains = p + 4, *bounds = p + 22, *inertia = p + 28, *linear = p + 34,
               *quadratic = p + 37, *inv = p + 40, *mat = p + 40 + 6 * n;
  double *rot = v[1].buf, *error = v[2].buf, *slot = (double*)v[8].buf + offset;
  const double *quat = v[3].buf, *start = v[4].buf, *pos = v[5].buf, *vel = v[6].buf,
               *omega = v[7].buf;
  double w[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  if (tracking) { /* ThrusterPilot.track */
    quat2mat(rot, quat);
    const double e[3] = {pr[0] - pos[0], pr[1] - pos[1], pr[2] - pos[2]};
    const double de[3] = {vr[0] - vel[0], vr[1] - vel[1], vr[2] - vel[2]};
    for (int i = 0; i < 3; i++) {
      const double r0 = rot[i], r1 = rot[3 + i], r2 = rot[6 + i];
      const double v_i = r0 * vr[0] + r1 * vr[1] + r2 * vr[2];
      const double err = r0 * e[0] + r1 * e[1] + r2 * e[2];
      const double kp = gains[3 * i], kd = gains[3 * i + 1], ki = gains[3 * i + 2];
      const double bound = bounds[i];
      double x = in[i] + err * period;
      x = x > -bound ? x : -bound;
      x = x < bound ? x : bound;
      in[i] = x;
      w[i] = inertia[i] * (r0 * ar[0] + r1 * ar[1] + r2 * ar[2] + kp * err +
                           kd * (r0 * de[0] + r1 * de[1] + r2 * de[2]) + ki * x) +
             (linear[i] + quadratic[i] * fabs(v_i)) * v_i;
    }
  }
  if (holding) { /* ThrusterPilot.hold_attitude */
    subquat(error, start, quat);
    for (int i = 3; i < 6; i++) {
      const double kp = gains[3 * i], kd = gains[3 * i + 1], ki = gains[3 * i + 2];
      const double bound = bounds[i], e_i = error[i - 3];
      double x = in[i] + e_i * period;
      x = x > -bound ? x : -bound;
      x = x < bound ? x : bound;
      in[i] = x;
      w[i] = inertia[i] * (0.0 + kp * e_i + kd * -omega[i - 3] + ki * x);
    }
  }
  if (tracking || holding) { /* ThrusterPilot.finish: the net buoyancy trimmed out */
    if (!tracking) quat2mat(rot, quat);
    for (int i = 0; i < 3; i++) w[i] -= rot[6 + i] * buoyancy;
  }
  /* Allocation.apply: sum() over the products in order, from 0 */
  double largest = 0.0;
  for (Py_ssize_t k = 0; k < n; k++) {
    double acc = 0.0;
    for (int j = 0; j < 6; j++) acc = acc + inv[6 * k + j] * w[j];
    f[k] = acc;
    const double size_k = fabs(acc);
    if (k == 0 || size_k > largest) largest = size_k; /* max(map(abs, forces)) */
  }
  if (largest > max_n) {
    const double scale = max_n / largest;
    for (Py_ssize_t k = 0; k < n; k++) f[k] = f[k] * scale;
  }
  for (int i = 0; i < 6; i++) {
    double acc = 0.0;
    for (Py_ssize_t k = 0; k < n; k++) acc = acc + mat[n * i + k] * f[k];
    slot[i] = acc;
  }
  *n_out = n;
  return 1;
}

/* The forces as a new list, the integrals into their list: the list, or NULL with the error
   set. */
static PyObject* thrust_result(PyObject* integral, const double* in, const double* f,
                               Py_ssize_t n) {
  PyObject* result = float_tuple(f, (int)n, 1);
  for (int i = 0; i < 6 && result != NULL; i++) {
    PyObject* x = PyFloat_FromDouble(in[i]);
    if (x == NULL) {
      Py_CLEAR(result);
    } else {
      PyList_SetItem(integral, i, x);
    }
  }
  return result;
}

/* thrust(block, quat2mat, subquat, integral, rot, error, quat, start_quat, pos, vel, omega,
   userdata, offset, p_ref, v_ref, a_ref, holding): see the module's docstring. */
static PyObject* thrust(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 17) {
    PyErr_Format(PyExc_TypeError, "_tick.thrust: expected 17 arguments, got %zd", nargs);
    return NULL;
  }
  PyObject* integral = args[3];
  double in[6];
  if (!thrust_integrals(integral, in, "thrust")) return NULL;
  const Py_ssize_t offset = PyLong_AsSsize_t(args[12]);
  if (offset == -1 && PyErr_Occurred()) return NULL;
  const int tracking = args[13] != Py_None;
  double pr[3], vr[3], ar[3];
  if (tracking && (!three(args[13], pr) || !three(args[14], vr) || !three(args[15], ar)))
    return NULL;
  const int holding = PyObject_IsTrue(args[16]);
  if (holding < 0) return NULL;
  quat2mat_fn quat2mat;
  subquat_fn subquat;
  if (!thrust_functions(args[1], args[2], &quat2mat, &subquat, "thrust")) return NULL;
  /* block, rot, error, quat, start_quat, pos, vel, omega, userdata */
  PyObject* const arrays[9] = {args[0], args[4], args[5], args[6], args[7], args[8], args[9],
                               args[10], args[11]};
  Py_buffer v[9];
  if (!thrust_arrays(arrays, v, "thrust")) return NULL;
  double f[16];
  Py_ssize_t n = 0;
  PyObject* result = NULL;
  if (thrust_period(v, quat2mat, subquat, offset, in, tracking, pr, vr, ar, holding, f, &n,
                    "thrust"))
    result = thrust_result(integral, in, f, n);
  for (int i = 0; i < 9; i++) PyBuffer_Release(&v[i]);
  return result;
}

/* motion/native.py's slot layout: a hull's block in d->userdata (SLOT_T0, SLOT_WATER_V,
   SLOT_WATER_A, SLOT_THRUST, SLOT_WAVES); tick_native.py checks native.py's are these. */
enum { VEH_T0 = 0, VEH_WATER_V = 1, VEH_WATER_A = 4, VEH_THRUST = 7, VEH_WAVES = 13 };

/* vehicle(block, quat2mat, subquat, integral, rot, error, quat, start_quat, pos, vel, omega,
   userdata, base, allocation, wrench, xfrc, wind, mode, terms, water, holding, t): see the
   module's docstring. */
static PyObject* vehicle(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 22) {
    PyErr_Format(PyExc_TypeError, "_tick.vehicle: expected 22 arguments, got %zd", nargs);
    return NULL;
  }
  PyObject* integral = args[3];
  double in[6], t, p[8], water[12];
  if (!thrust_integrals(integral, in, "vehicle") || !as_double(args[21], &t)) return NULL;
  const Py_ssize_t base = PyLong_AsSsize_t(args[12]);
  if (base == -1 && PyErr_Occurred()) return NULL;
  const long mode = PyLong_AsLong(args[17]);
  if (mode == -1 && PyErr_Occurred()) return NULL;
  static const int n_terms[3] = {3, 7, 8};
  PyObject *terms = args[18], *water_obj = args[19];
  if (mode < 0 || mode > 2 || !PyTuple_CheckExact(terms) ||
      PyTuple_GET_SIZE(terms) != n_terms[mode] || !PyTuple_CheckExact(water_obj) ||
      (PyTuple_GET_SIZE(water_obj) != 6 && PyTuple_GET_SIZE(water_obj) != 12)) {
    PyErr_SetString(PyExc_TypeError, "_tick.vehicle: a mode of 0, 1 or 2, its terms and the "
                    "water (a tuple of 6 or 12 floats)");
    return NULL;
  }
  const Py_ssize_t n_water = PyTuple_GET_SIZE(water_obj);
  for (int i = 0; i < n_terms[mode]; i++)
    if (!as_double(PyTuple_GET_ITEM(terms, i), &p[i])) return NULL;
  for (Py_ssize_t i = 0; i < n_water; i++)
    if (!as_double(PyTuple_GET_ITEM(water_obj, i), &water[i])) return NULL;
  const int holding = PyObject_IsTrue(args[20]);
  if (holding < 0) return NULL;
  quat2mat_fn quat2mat;
  subquat_fn subquat;
  if (!thrust_functions(args[1], args[2], &quat2mat, &subquat, "vehicle")) return NULL;
  PyObject* const arrays[9] = {args[0], args[4], args[5], args[6], args[7], args[8], args[9],
                               args[10], args[11]};
  Py_buffer v[9], w[3]; /* the thruster's; the drift's wrench (6), xfrc (6) and wind (3) */
  if (!thrust_arrays(arrays, v, "vehicle")) return NULL;
  int got = 0;
  if (mode != 0) { /* a drift's own arrays */
    static const Py_ssize_t least[3] = {6, 6, 3};
    for (; got < 3; got++) {
      const int ok = uwoc_float64(args[14 + got], &w[got], 1);
      if (ok <= 0 || w[got].len < least[got] * (Py_ssize_t)sizeof(double)) {
        if (ok > 0) PyBuffer_Release(&w[got]);
        if (ok >= 0) PyErr_SetString(PyExc_ValueError, "_tick.vehicle: expected writable "
                                     "float64 arrays: wrench and xfrc of 6, wind of 3");
        break;
      }
    }
  }
  PyObject* result = NULL;
  const Py_ssize_t need = base + (n_water == 12 ? VEH_WAVES + 6 : VEH_THRUST + 6);
  if ((mode == 0 || got == 3) && (base < 0 || v[8].len < need * (Py_ssize_t)sizeof(double))) {
    PyErr_SetString(PyExc_ValueError, "_tick.vehicle: a userdata of another size");
  } else if (mode == 0 || got == 3) {
    const double* pos = v[5].buf;
    double pr[3] = {0.0, 0.0, 0.0}, vr[3] = {0.0, 0.0, 0.0}, ar[3] = {0.0, 0.0, 0.0}, u[3];
    int tracking = 1, finite = 1;
    if (mode == 0) { /* Station.apply: the start position at rest */
      for (int i = 0; i < 3; i++) pr[i] = p[i];
    } else if (mode == 1) { /* SwayDrift._drive: sway_reference */
      sway_reference(p, t, pr, vr, ar);
    } else { /* WavesDrift._drive: wave_velocity_xyz at the hull */
      tracking = 0;
      finite = wave_velocity(p, pos, t, u);
    }
    if (!finite) { /* CPython's math may raise: the reference computes that period */
      result = Py_NewRef(Py_False);
    } else {
      double f[16];
      Py_ssize_t n = 0;
      /* Drift.apply: the drift's own force (none with thrusters) and, for the waves, the
         medium's velocity, before the pilot's period */
      if (thrust_period(v, quat2mat, subquat, base + VEH_THRUST, in, tracking, pr, vr, ar,
                        holding, f, &n, "vehicle")) {
        if (mode != 0) {
          double *wrench = w[0].buf, *xfrc = w[1].buf, *wind = w[2].buf;
          wrench[0] = wrench[1] = wrench[2] = 0.0;
          if (mode == 2)
            for (int i = 0; i < 3; i++) wind[i] = p[5 + i] + u[i];
          for (int i = 0; i < 6; i++) xfrc[i] = wrench[i];
        }
        /* ThrusterPilot.write_water: t, the uniform water's velocity and acceleration, the
           waves' parameters */
        double* slot = (double*)v[8].buf + base; /* its size checked above */
        slot[VEH_T0] = t;
        for (int i = 0; i < 3; i++) slot[VEH_WATER_V + i] = water[i];
        for (int i = 0; i < 3; i++) slot[VEH_WATER_A + i] = water[3 + i];
        if (n_water == 12)
          for (int i = 0; i < 6; i++) slot[VEH_WAVES + i] = water[6 + i];
        PyObject* forces = thrust_result(integral, in, f, n);
        if (forces != NULL) {
          if (PyObject_SetAttrString(args[13], "forces", forces) == 0)
            result = Py_NewRef(Py_True);
          Py_DECREF(forces);
        }
      }
    }
  }
  for (int i = 0; i < got; i++) PyBuffer_Release(&w[i]);
  for (int i = 0; i < 9; i++) PyBuffer_Release(&v[i]);
  return result;
}

/* row[index[i]] = v[i] for the count doubles v, into a float64 row: 1, or 0 with an error. */
static int put_doubles(PyObject* row_obj, PyObject* index, const double* v, Py_ssize_t count) {
  if (!PyTuple_CheckExact(index) || PyTuple_GET_SIZE(index) != count) {
    PyErr_Format(PyExc_ValueError, "_tick.steer: expected a tuple of %zd columns", count);
    return 0;
  }
  Py_buffer view;
  if (!doubles(row_obj, &view, -1, "steer")) return 0;
  double* row = (double*)view.buf;
  const Py_ssize_t length = view.len / (Py_ssize_t)sizeof(double);
  int ok = 1;
  for (Py_ssize_t i = 0; i < count && ok; i++) {
    const Py_ssize_t at = PyLong_AsSsize_t(PyTuple_GET_ITEM(index, i));
    if (at == -1 && PyErr_Occurred()) {
      ok = 0;
    } else if (at < 0 || at >= length) {
      PyErr_Format(PyExc_IndexError, "_tick.steer: index %zd outside a row of %zd", at, length);
      ok = 0;
    } else {
      row[at] = v[i];
    }
  }
  PyBuffer_Release(&view);
  return ok;
}

/* The first n floats of a sequence (a list, tuple or array; a float64 array read through its
   buffer, without a scalar per item) into out. */
static int floats_of(PyObject* seq, Py_ssize_t n, double* out) {
  if (!PyList_CheckExact(seq) && !PyTuple_CheckExact(seq)) {
    Py_buffer view;
    const int got = PyObject_CheckBuffer(seq) ? uwoc_float64(seq, &view, 0) : -1;
    if (got == 0) PyErr_Clear(); /* not C-contiguous: read as a sequence */
    if (got > 0) {
      const int ok = view.len >= n * (Py_ssize_t)sizeof(double);
      if (ok) memcpy(out, view.buf, (size_t)n * sizeof(double));
      PyBuffer_Release(&view);
      if (!ok) PyErr_SetString(PyExc_ValueError, "_tick.steer: a sequence too short");
      return ok;
    }
  }
  PyObject* fast = PySequence_Fast(seq, "_tick.steer: expected a sequence of floats");
  if (fast == NULL) return 0;
  int ok = PySequence_Fast_GET_SIZE(fast) >= n;
  if (!ok) PyErr_SetString(PyExc_ValueError, "_tick.steer: a sequence too short");
  PyObject** items = PySequence_Fast_ITEMS(fast);
  for (Py_ssize_t i = 0; i < n && ok; i++) ok = as_double(items[i], &out[i]);
  Py_DECREF(fast);
  return ok;
}

/* steer(ctrl, gaps, half_gap, period, backlash, ids, rate_0, rate_1, scan_0, scan_1, two,
   block, encoder_0, encoder_1, qvel, pan_dof, tilt_dof, row, index, x_hat, u, psi_deg, nis,
   updated, searching, state, to_rad_s, angles): see the module's docstring. */
static PyObject* steer(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 28) {
    PyErr_Format(PyExc_TypeError, "_tick.steer: expected 28 arguments, got %zd", nargs);
    return NULL;
  }
  PyObject* sent = send(self, args, 11);
  if (sent == NULL) return NULL;
  Py_DECREF(sent);
  const Py_ssize_t pan_dof = PyLong_AsSsize_t(args[15]), tilt_dof = PyLong_AsSsize_t(args[16]);
  if (PyErr_Occurred()) return NULL;
  double joint[2];
  Py_buffer qvel;
  const int got_qvel = uwoc_float64(args[14], &qvel, 0); /* read only */
  if (got_qvel <= 0) {
    if (got_qvel < 0) PyErr_SetString(PyExc_ValueError, "_tick.steer: expected a float64 qvel");
    return NULL;
  }
  const Py_ssize_t n_dof = qvel.len / (Py_ssize_t)sizeof(double);
  const int inside = pan_dof >= 0 && pan_dof < n_dof && tilt_dof >= 0 && tilt_dof < n_dof;
  if (inside) {
    joint[0] = ((double*)qvel.buf)[pan_dof];
    joint[1] = ((double*)qvel.buf)[tilt_dof];
  }
  PyBuffer_Release(&qvel);
  if (!inside) {
    PyErr_SetString(PyExc_IndexError, "_tick.steer: a dof outside qvel");
    return NULL;
  }
  PyObject* ids = args[5]; /* send checked it: a tuple of 6 */
  PyObject* joints[2] = {PyFloat_FromDouble(joint[0]), PyFloat_FromDouble(joint[1])};
  PyObject* planned = NULL;
  if (joints[0] != NULL && joints[1] != NULL) {
    PyObject* const first_args[10] = {
        args[0], args[11], PyTuple_GET_ITEM(ids, 0), PyTuple_GET_ITEM(ids, 1),
        PyTuple_GET_ITEM(ids, 2), PyTuple_GET_ITEM(ids, 3), args[12], args[13], joints[0],
        joints[1]};
    planned = first(self, first_args, 10);
  }
  Py_XDECREF(joints[0]);
  Py_XDECREF(joints[1]);
  if (planned == NULL || planned == Py_None) return planned; /* None: the reference plans */
  /* trace.pointing_values, then the supervisor's state and the gimbal's angles */
  const int two = PyObject_IsTrue(args[10]);
  const double deg = M_PI / 180.0; /* np.pi / 180.0 */
  double x[5], u[2], psi[2], rate[2], nis, to_rad_s, state, v[19];
  int ok = two >= 0 && floats_of(args[19], two ? 5 : 3, x) &&
           floats_of(args[20], two ? 2 : 1, u) && floats_of(args[21], two ? 2 : 1, psi) &&
           as_double(args[6], &rate[0]) && as_double(args[7], &rate[1]) &&
           as_double(args[22], &nis) && as_double(args[25], &state) &&
           as_double(args[26], &to_rad_s);
  const int updated = ok ? PyObject_IsTrue(args[23]) : 0;
  const int searching = ok ? PyObject_IsTrue(args[24]) : 0;
  Py_ssize_t n = 0;
  if (ok && updated >= 0 && searching >= 0) {
    v[n++] = x[0];
    v[n++] = x[1] * deg;
    v[n++] = x[2] * to_rad_s;
    v[n++] = u[0];
    v[n++] = psi[0] * deg;
    v[n++] = rate[0];
    v[n++] = joint[0];
    v[n++] = nis;
    v[n++] = updated ? 1.0 : 0.0;
    if (two) {
      v[n++] = x[3] * deg;
      v[n++] = x[4] * to_rad_s;
      v[n++] = u[1];
      v[n++] = psi[1] * deg;
    }
    v[n++] = rate[1];
    v[n++] = joint[1];
    v[n++] = searching ? 1.0 : 0.0;
    v[n++] = state;
    if (args[27] != Py_None) {
      ok = floats_of(args[27], 2, v + n);
      n += 2;
    }
    if (ok) ok = put_doubles(args[17], args[18], v, n);
  } else {
    ok = 0;
  }
  if (!ok) {
    Py_DECREF(planned);
    return NULL;
  }
  return planned;
}

/* steer_whole(end, bound, k, row, meas, view_v): End._steer (sim/end.py) whole on its steady
   path, its Python reference's steps in its order: the scan's angles, eq6 (bound's eq6, or
   end.eq6_rates where it gives None), the sample's gate, the detector's variances (the
   tracker's x1_hat, the chain's pair or noise_variance), the encoder's angles, the Reading,
   the supervisor's compiled period (or its tick, command and scan_deg), then steer above
   (send, the command stage's first Goal Velocities, the row's pointing columns), or where
   steer leaves the tick to the Python reference end._steer_tail. end's attributes that
   change each period are read and written on it (_u_prev, _encoder_deg, _encoder_now_rad,
   the stage's first and second); bound (End.begin, WHOLE_STEER's order in end.py) holds the
   rest. Returns None. */
enum {
  B_QPOS, B_SCAN_PAN, B_SCAN_TILT, B_TWO, B_EQ6, B_EQ6_ARGS, B_EQ6_RATES, B_SERVO, B_LIMIT,
  B_TO_RAD_S, B_RATE_DEG, B_MIN_SIGNAL, B_DETECTOR_NOISE, B_X1_OF, B_TRACKER, B_PAIR, B_CHAIN,
  B_NOISE_VARIANCE, B_VARIANCE, B_QUADRANT, B_ENCODER, B_PAN_Q, B_TILT_Q, B_COUNT, B_READING,
  B_SUPERVISOR, B_TRACE_X, B_SEND_ARGS, B_BLOCK, B_QVEL, B_PAN_DOF, B_TILT_DOF, B_INDEX,
  B_ANGLES, B_STAGE, B_TAIL, B_DEG, B_N
};

/* Measurement's fields that _steer reads (optics/channel.py; tests/test_steer_whole.py). */
enum { M_V_D = 0, M_QPD_PAN = 12, M_QPD_TILT = 13, M_SATURATED = 14, M_N = 15 };

static PyObject* s_u_prev;
static PyObject* s_encoder_deg;
static PyObject* s_encoder_now_rad;
static PyObject* s_compiled_period;
static PyObject* s_period_plan;
static PyObject* s_x_hat;
static PyObject* s_tick;
static PyObject* s_searching;
static PyObject* s_command;
static PyObject* s_scan_deg;
static PyObject* s_nis;
static PyObject* s_state;
static PyObject* s_first;
static PyObject* s_second;
static PyObject* s_x;
static PyObject* s_fraction;

static int steer_names(void) {
  struct { PyObject** slot; const char* name; } names[] = {
      {&s_u_prev, "_u_prev"}, {&s_encoder_deg, "_encoder_deg"},
      {&s_encoder_now_rad, "_encoder_now_rad"}, {&s_compiled_period, "compiled_period"},
      {&s_period_plan, "period_plan"}, {&s_x_hat, "x_hat"}, {&s_tick, "tick"},
      {&s_searching, "searching"}, {&s_command, "command"}, {&s_scan_deg, "scan_deg"},
      {&s_nis, "nis"}, {&s_state, "state"}, {&s_first, "first"}, {&s_second, "second"},
      {&s_x, "x"}, {&s_fraction, "fraction"}};
  for (size_t i = 0; i < sizeof(names) / sizeof(names[0]); i++) {
    *names[i].slot = PyUnicode_InternFromString(names[i].name);
    if (*names[i].slot == NULL) return 0;
  }
  return 1;
}

/* The n items of a sequence (a tuple or list) as new references: 1, or 0 with an error
   (Python's unpacking's ValueError for another length). */
static int unpack(PyObject* seq, Py_ssize_t n, PyObject** out) {
  PyObject* fast = PySequence_Fast(seq, "cannot unpack a non-sequence");
  if (fast == NULL) return 0;
  if (PySequence_Fast_GET_SIZE(fast) != n) {
    PyErr_Format(PyExc_ValueError, "expected %zd values to unpack, got %zd", n,
                 PySequence_Fast_GET_SIZE(fast));
    Py_DECREF(fast);
    return 0;
  }
  for (Py_ssize_t i = 0; i < n; i++) out[i] = Py_NewRef(PySequence_Fast_GET_ITEM(fast, i));
  Py_DECREF(fast);
  return 1;
}

/* The owned references a steer_whole call makes, released together at its end. */
#define KEEP_MAX 80
typedef struct {
  PyObject* refs[KEEP_MAX];
  int n;
} Kept;

static PyObject* keep(Kept* kept, PyObject* obj) {
  if (obj == NULL) return NULL;
  if (kept->n == KEEP_MAX) { /* more than a call makes: never on its paths */
    Py_DECREF(obj);
    PyErr_SetString(PyExc_RuntimeError, "_tick.steer_whole: too many references");
    return NULL;
  }
  kept->refs[kept->n++] = obj;
  return obj;
}

static PyObject* float_of(Kept* kept, double v) { return keep(kept, PyFloat_FromDouble(v)); }

/* unpack, its n items kept: 1, or 0 with an error. */
static int unpack_kept(Kept* kept, PyObject* seq, Py_ssize_t n, PyObject** out) {
  if (!unpack(seq, n, out)) return 0;
  int ok = 1;
  for (Py_ssize_t i = 0; i < n; i++)
    if (ok) {
      ok = keep(kept, out[i]) != NULL;
    } else {
      Py_DECREF(out[i]);
    }
  return ok;
}

static PyObject* steer_whole_body(PyObject* self, PyObject* const* args, Kept* kept) {
  PyObject *end = args[0], *bound = args[1], *k = args[2], *row = args[3], *meas = args[4],
           *view_v = args[5];
  if (!PyTuple_CheckExact(bound) || PyTuple_GET_SIZE(bound) != B_N || !PyTuple_Check(meas) ||
      PyTuple_GET_SIZE(meas) < M_N) {
    PyErr_SetString(PyExc_TypeError, "_tick.steer_whole: expected End's bound tuple and a "
                                     "Measurement");
    return NULL;
  }
  PyObject* const* b = &PyTuple_GET_ITEM(bound, 0);
  const int two = PyObject_IsTrue(b[B_TWO]);
  double deg;
  if (two < 0 || !as_double(b[B_DEG], &deg)) return NULL;
  /* psi_deg: the scan's angles; angles: the gimbal's joints (qpos does not move in a tick) */
  const Py_ssize_t scan_pan = PyLong_AsSsize_t(b[B_SCAN_PAN]),
                   scan_tilt = PyLong_AsSsize_t(b[B_SCAN_TILT]),
                   pan_q = PyLong_AsSsize_t(b[B_PAN_Q]), tilt_q = PyLong_AsSsize_t(b[B_TILT_Q]);
  if (PyErr_Occurred()) return NULL;
  double scan_q[2], joint_q[2];
  {
    Py_buffer view;
    const int got = uwoc_float64(b[B_QPOS], &view, 0);
    if (got <= 0) {
      if (got < 0) PyErr_SetString(PyExc_ValueError, "_tick.steer_whole: expected a float64 "
                                                     "qpos");
      return NULL;
    }
    const Py_ssize_t length = view.len / (Py_ssize_t)sizeof(double);
    const Py_ssize_t at[4] = {scan_pan, scan_tilt, pan_q, tilt_q};
    for (int i = 0; i < 4; i++)
      if (at[i] < 0 || at[i] >= length) {
        PyBuffer_Release(&view);
        PyErr_SetString(PyExc_IndexError, "_tick.steer_whole: a joint outside qpos");
        return NULL;
      }
    const double* q = (const double*)view.buf;
    scan_q[0] = q[scan_pan];
    scan_q[1] = q[scan_tilt];
    joint_q[0] = q[pan_q];
    joint_q[1] = q[tilt_q];
    PyBuffer_Release(&view);
  }
  PyObject* psi_deg = keep(kept, PyList_New(0));
  PyObject* psi0 = float_of(kept, scan_q[0] / deg);
  if (psi_deg == NULL || psi0 == NULL || PyList_Append(psi_deg, psi0) < 0) return NULL;
  PyObject* psi1 = NULL;
  if (two) {
    psi1 = float_of(kept, scan_q[1] / deg);
    if (psi1 == NULL || PyList_Append(psi_deg, psi1) < 0) return NULL;
  }
  /* eq. 6 */
  PyObject* rate_deg = b[B_RATE_DEG];
  PyObject* u_prev = keep(kept, PyObject_GetAttr(end, s_u_prev));
  if (u_prev == NULL) return NULL;
  PyObject* eq6_args = b[B_EQ6_ARGS];
  if (!PyTuple_CheckExact(eq6_args) || PyTuple_GET_SIZE(eq6_args) > 12) {
    PyErr_SetString(PyExc_TypeError, "_tick.steer_whole: eq6's arguments");
    return NULL;
  }
  PyObject* call[24];
  call[0] = rate_deg;
  call[1] = u_prev;
  for (Py_ssize_t i = 0; i < PyTuple_GET_SIZE(eq6_args); i++)
    call[2 + i] = PyTuple_GET_ITEM(eq6_args, i);
  PyObject* got = keep(kept, PyObject_Vectorcall(b[B_EQ6], call,
                                                 2 + PyTuple_GET_SIZE(eq6_args), NULL));
  if (got == NULL) return NULL;
  if (got == Py_None) {
    PyObject* const ref[5] = {b[B_SERVO], rate_deg, u_prev, b[B_LIMIT], b[B_TO_RAD_S]};
    got = keep(kept, PyObject_Vectorcall(b[B_EQ6_RATES], ref, 5, NULL));
    if (got == NULL) return NULL;
  }
  PyObject* pair[2];
  if (!unpack_kept(kept, got, 2, pair)) return NULL;
  PyObject *rate_cmd = pair[0], *applied = pair[1];
  /* the sample's gate */
  PyObject *v_d = PyTuple_GET_ITEM(meas, M_V_D), *saturated = PyTuple_GET_ITEM(meas, M_SATURATED);
  PyObject* level = b[B_MIN_SIGNAL] == Py_None ? view_v : b[B_MIN_SIGNAL];
  PyObject* updated = keep(kept, PyObject_RichCompare(v_d, level, Py_GE));
  if (updated == NULL) return NULL;
  const int above = PyObject_IsTrue(updated);
  if (above < 0) return NULL;
  if (above) {
    const int clipped = PyObject_IsTrue(saturated);
    if (clipped < 0) return NULL;
    updated = clipped ? Py_False : Py_True;
  }
  /* the detector's variances */
  PyObject *extra = float_of(kept, 0.0), *variance = b[B_VARIANCE];
  PyObject* zero = extra;
  if (extra == NULL) return NULL;
  const int detector_noise = PyObject_IsTrue(b[B_DETECTOR_NOISE]);
  if (detector_noise < 0) return NULL;
  if (detector_noise) {
    PyObject* x1_hat;
    if (b[B_X1_OF] != Py_None) {
      x1_hat = keep(kept, PyObject_CallNoArgs(b[B_X1_OF]));
    } else {
      PyObject* x = keep(kept, PyObject_GetAttr(b[B_TRACKER], s_x));
      x1_hat = x == NULL ? NULL : keep(kept, PySequence_GetItem(x, 0));
    }
    if (x1_hat == NULL) return NULL;
    PyObject* both = Py_None;
    if (b[B_PAIR] != Py_None) {
      PyObject* const pa[3] = {b[B_CHAIN], x1_hat, v_d};
      both = keep(kept, PyObject_Vectorcall(b[B_PAIR], pa, 3, NULL));
      if (both == NULL) return NULL;
    }
    if (both != Py_None) {
      PyObject* two_v[2];
      if (!unpack_kept(kept, both, 2, two_v)) return NULL;
      extra = two_v[0];
      variance = two_v[1];
    } else {
      const int negative = PyObject_RichCompareBool(zero, x1_hat, Py_GT);
      if (negative < 0) return NULL;
      PyObject* at = negative ? zero : x1_hat;
      extra = keep(kept, PyObject_Vectorcall(b[B_NOISE_VARIANCE], &at, 1, NULL));
      if (extra == NULL) return NULL;
    }
  }
  /* the quadrant's differences */
  PyObject* qpd = Py_None;
  const int quadrant = PyObject_IsTrue(b[B_QUADRANT]);
  if (quadrant < 0) return NULL;
  if (quadrant) {
    PyObject *qpan = PyTuple_GET_ITEM(meas, M_QPD_PAN), *qtilt = PyTuple_GET_ITEM(meas, M_QPD_TILT);
    double v;
    if (!as_double(qpan, &v)) return NULL;
    if (isfinite(v)) {
      qpd = keep(kept, PyTuple_Pack(2, qpan, qtilt));
      if (qpd == NULL) return NULL;
    }
  }
  /* the encoder's angles, this tick's kept for the next and for the servo */
  PyObject* const ea[4] = {b[B_QPOS], b[B_PAN_Q], b[B_TILT_Q], b[B_COUNT]};
  PyObject* now_rad = keep(kept, PyObject_Vectorcall(b[B_ENCODER], ea, 4, NULL));
  if (now_rad == NULL || PyObject_SetAttr(end, s_encoder_now_rad, now_rad) < 0) return NULL;
  PyObject* pan_tilt[2];
  if (!unpack_kept(kept, now_rad, 2, pan_tilt)) return NULL;
  double pan, tilt;
  if (!as_double(pan_tilt[0], &pan) || !as_double(pan_tilt[1], &tilt)) return NULL;
  PyObject* last = keep(kept, PyObject_GetAttr(end, s_encoder_deg));
  PyObject* last_pt[2];
  if (last == NULL || !unpack_kept(kept, last, 2, last_pt)) return NULL;
  PyObject *pan_deg = float_of(kept, pan / deg), *tilt_deg = float_of(kept, tilt / deg);
  if (pan_deg == NULL || tilt_deg == NULL) return NULL;
  PyObject* now = keep(kept, PyTuple_Pack(2, pan_deg, tilt_deg));
  if (now == NULL || PyObject_SetAttr(end, s_encoder_deg, now) < 0) return NULL;
  PyObject* d_pan = keep(kept, PyNumber_Subtract(pan_deg, last_pt[0]));
  PyObject* d_tilt = keep(kept, PyNumber_Subtract(tilt_deg, last_pt[1]));
  if (d_pan == NULL || d_tilt == NULL) return NULL;
  /* the Reading (tuple.__new__ on its fields in order) */
  PyObject* psi = keep(kept, PyTuple_Pack(2, psi0, two ? psi1 : zero));
  PyObject* rate = keep(kept, PyTuple_Pack(2, d_pan, d_tilt));
  if (psi == NULL || rate == NULL) return NULL;
  PyObject* fields = keep(kept, PyTuple_Pack(6, v_d, psi, rate, qpd, extra, Py_False));
  PyObject* packed = fields == NULL ? NULL : keep(kept, PyTuple_Pack(1, fields));
  if (packed == NULL) return NULL;
  if (!PyType_Check(b[B_READING])) {
    PyErr_SetString(PyExc_TypeError, "_tick.steer_whole: expected the Reading type");
    return NULL;
  }
  PyObject* reading = keep(kept, PyTuple_Type.tp_new((PyTypeObject*)b[B_READING], packed,
                                                     NULL));
  if (reading == NULL) return NULL;
  if (variance == Py_None) {
    const int negative = PyObject_RichCompareBool(zero, v_d, Py_GT);
    if (negative < 0) return NULL;
    PyObject* at = negative ? zero : v_d;
    variance = keep(kept, PyObject_Vectorcall(b[B_NOISE_VARIANCE], &at, 1, NULL));
    if (variance == NULL) return NULL;
  }
  /* the supervisor: its compiled period, else its tick and the command */
  PyObject* supervisor = b[B_SUPERVISOR];
  const Py_ssize_t k_now = PyLong_AsSsize_t(k);
  if (k_now == -1 && PyErr_Occurred()) return NULL;
  PyObject* k_next = keep(kept, PyLong_FromSsize_t(k_now + 1));
  PyObject* compiled = keep(kept, PyObject_GetAttr(supervisor, s_compiled_period));
  if (k_next == NULL || compiled == NULL) return NULL;
  PyObject *decided = NULL, *u = Py_None, *scan = Py_None, *x_hat, *searching = Py_False;
  got = Py_None;
  if (compiled != Py_None) {
    PyObject* plan_ = keep(kept, PyObject_GetAttr(supervisor, s_period_plan));
    if (plan_ == NULL) return NULL;
    PyObject* const ca[10] = {supervisor, reading, updated, applied, now, variance,
                              saturated, rate_deg, k_next, plan_};
    got = keep(kept, PyObject_Vectorcall(compiled, ca, 10, NULL));
    if (got == NULL) return NULL;
  }
  if (got != Py_None) {
    PyObject* three_[3];
    if (!unpack_kept(kept, got, 3, three_)) return NULL;
    decided = three_[0];
    u = three_[1];
    scan = three_[2];
    x_hat = keep(kept, PyObject_GetAttr(decided, s_x_hat));
    if (x_hat == NULL) return NULL;
  } else {
    PyObject* const ta[8] = {supervisor, reading, updated, applied, rate, now, variance,
                             saturated};
    decided = keep(kept, PyObject_VectorcallMethod(s_tick, ta,
                                                   8, NULL));
    if (decided == NULL) return NULL;
    searching = keep(kept, PyObject_GetAttr(supervisor, s_searching));
    x_hat = searching == NULL ? NULL : keep(kept, PyObject_GetAttr(decided, s_x_hat));
    if (x_hat == NULL) return NULL;
    if (b[B_TRACE_X] != Py_None) {
      x_hat = keep(kept, PyObject_Vectorcall(b[B_TRACE_X], &x_hat, 1, NULL));
      if (x_hat == NULL) return NULL;
    }
  }
  if (u == Py_None) {
    PyObject* const ua[3] = {supervisor, decided, rate_deg};
    u = keep(kept, PyObject_VectorcallMethod(s_command, ua,
                                             3, NULL));
    if (u == NULL) return NULL;
  }
  if (scan == Py_None) {
    PyObject* const sa[2] = {supervisor, k_next};
    scan = keep(kept, PyObject_VectorcallMethod(s_scan_deg, sa,
                                                2, NULL));
    if (scan == NULL) return NULL;
  }
  PyObject* angles = Py_None;
  const int with_angles = PyObject_IsTrue(b[B_ANGLES]);
  if (with_angles < 0) return NULL;
  if (with_angles) {
    PyObject *a0 = float_of(kept, joint_q[0]), *a1 = float_of(kept, joint_q[1]);
    angles = a0 == NULL || a1 == NULL ? NULL : keep(kept, PyTuple_Pack(2, a0, a1));
    if (angles == NULL) return NULL;
  }
  if (PyObject_SetAttr(end, s_u_prev, u) < 0) return NULL;
  /* send, the stage's first Goal Velocities and the row (steer) */
  PyObject* send_args = b[B_SEND_ARGS];
  if (!PyTuple_CheckExact(send_args) || PyTuple_GET_SIZE(send_args) != 6) {
    PyErr_SetString(PyExc_TypeError, "_tick.steer_whole: send's six arguments");
    return NULL;
  }
  PyObject *r0 = keep(kept, PySequence_GetItem(rate_cmd, 0)),
           *r1 = keep(kept, PySequence_GetItem(rate_cmd, 1)),
           *s0 = keep(kept, PySequence_GetItem(scan, 0)),
           *s1 = two ? keep(kept, PySequence_GetItem(scan, 1)) : zero;
  PyObject* tracker = b[B_TRACKER];
  PyObject* nis = keep(kept, PyObject_GetAttr(tracker, s_nis));
  PyObject* state = nis == NULL ? NULL : keep(kept, PyObject_GetAttr(supervisor, s_state));
  if (r0 == NULL || r1 == NULL || s0 == NULL || s1 == NULL || state == NULL) return NULL;
  PyObject* sa[28];
  for (int i = 0; i < 6; i++) sa[i] = PyTuple_GET_ITEM(send_args, i);
  PyObject* const rest[22] = {r0, r1, s0, s1, b[B_TWO], b[B_BLOCK], pan_tilt[0], pan_tilt[1],
                              b[B_QVEL], b[B_PAN_DOF], b[B_TILT_DOF], row, b[B_INDEX], x_hat,
                              u, psi_deg, nis, updated, searching, state, b[B_TO_RAD_S],
                              angles};
  memcpy(sa + 6, rest, sizeof(rest));
  PyObject* planned = keep(kept, steer(self, sa, 28));
  if (planned == NULL) return NULL;
  if (planned == Py_None) { /* sent; the command stage's Python reference plans this tick */
    PyObject* tail[8] = {end, rate_cmd, x_hat, u, psi_deg, updated, searching, angles};
    PyObject* done = PyObject_Vectorcall(b[B_TAIL], tail + 1,
                                         7 | PY_VECTORCALL_ARGUMENTS_OFFSET, NULL);
    if (done == NULL) return NULL;
    Py_DECREF(done);
    Py_RETURN_NONE;
  }
  PyObject* four[4];
  if (!unpack_kept(kept, planned, 4, four)) return NULL;
  PyObject* firsts = keep(kept, PyList_New(2));
  PyObject* seconds = keep(kept, PyList_New(2));
  if (firsts == NULL || seconds == NULL) return NULL;
  PyList_SET_ITEM(firsts, 0, Py_NewRef(four[0]));
  PyList_SET_ITEM(firsts, 1, Py_NewRef(four[2]));
  PyList_SET_ITEM(seconds, 0, Py_NewRef(four[1]));
  PyList_SET_ITEM(seconds, 1, Py_NewRef(four[3]));
  if (PyObject_SetAttr(b[B_STAGE], s_first, firsts) < 0 ||
      PyObject_SetAttr(b[B_STAGE], s_second, seconds) < 0)
    return NULL;
  Py_RETURN_NONE;
}

static PyObject* steer_whole(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 6) {
    PyErr_Format(PyExc_TypeError, "_tick.steer_whole: expected 6 arguments, got %zd", nargs);
    return NULL;
  }
  Kept kept = {{NULL}, 0};
  PyObject* result = steer_whole_body(self, args, &kept);
  for (int i = 0; i < kept.n; i++) Py_DECREF(kept.refs[i]);
  return result;
}

/* row_checked(row, index, huge, last, limit, k): ClosedLoop._check_row's test of a row that
   passes it (sim/loop.py): row's values at index (the checked columns, then the off-axis
   angle), their absolute values summed below huge / 2 (so each, and the reference's own sum
   however it adds, is below huge), and unless k is 0 the off-axis angle turned from last's
   by no more than limit; returns (the first value, the off-axis angle), the loop's next
   last row, or None where the Python reference must judge the row (it raises). */
static PyObject* row_checked(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 6) {
    PyErr_Format(PyExc_TypeError, "_tick.row_checked: expected 6 arguments, got %zd", nargs);
    return NULL;
  }
  PyObject *index = args[1], *last = args[3];
  if (!PyTuple_CheckExact(index) || PyTuple_GET_SIZE(index) < 2 || !PyTuple_CheckExact(last) ||
      PyTuple_GET_SIZE(last) != 2) {
    PyErr_SetString(PyExc_TypeError, "_tick.row_checked: expected a tuple of columns and the "
                                     "last row's pair");
    return NULL;
  }
  double huge, limit, last_off;
  const long k = PyLong_AsLong(args[5]);
  if (!as_double(args[2], &huge) || !as_double(args[4], &limit) ||
      !as_double(PyTuple_GET_ITEM(last, 1), &last_off) || (k == -1 && PyErr_Occurred()))
    return NULL;
  Py_buffer view;
  const int got = uwoc_float64(args[0], &view, 0);
  if (got <= 0) {
    if (got < 0) PyErr_SetString(PyExc_ValueError, "_tick.row_checked: expected a float64 row");
    return NULL;
  }
  const double* row = (const double*)view.buf;
  const Py_ssize_t length = view.len / (Py_ssize_t)sizeof(double);
  const Py_ssize_t n = PyTuple_GET_SIZE(index);
  double sum = 0.0, first = 0.0, off = 0.0;
  for (Py_ssize_t i = 0; i < n; i++) {
    const Py_ssize_t at = PyLong_AsSsize_t(PyTuple_GET_ITEM(index, i));
    if (at == -1 && PyErr_Occurred()) {
      PyBuffer_Release(&view);
      return NULL;
    }
    if (at < 0 || at >= length) {
      PyBuffer_Release(&view);
      PyErr_SetString(PyExc_IndexError, "_tick.row_checked: a column outside the row");
      return NULL;
    }
    const double v = row[at];
    if (i == 0) first = v;
    if (i == n - 1) {
      off = v;
    } else {
      sum += fabs(v);
    }
  }
  PyBuffer_Release(&view);
  if (!(sum < 0.5 * huge)) Py_RETURN_NONE;
  if (k && fabs(off - last_off) > limit) Py_RETURN_NONE;
  const double pair[2] = {first, off};
  return float_tuple(pair, 2, 0);
}

/* waterline(surface, rows, hulls, downs, heights, bare): motion/hull.py Waterline.tick's
   steady period: each hull's submerged fraction from its subtree_com row (rows: held
   buffers), clipped as the reference clips it, is the fraction it holds (hulls' fraction),
   no hull whose own hydrodynamics know no surface (bare) is out of the water and none is
   below the seabed: True, nothing for the reference to do; else False (nothing done: the
   reference then scales or raises). */
static PyObject* waterline(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 6) {
    PyErr_Format(PyExc_TypeError, "_tick.waterline: expected 6 arguments, got %zd", nargs);
    return NULL;
  }
  PyObject *rows_ = args[1], *hulls = args[2], *downs = args[3], *heights = args[4],
           *bare = args[5];
  double surface;
  if (!as_double(args[0], &surface)) return NULL;
  const Py_ssize_t n = PyTuple_Check(rows_) ? PyTuple_GET_SIZE(rows_) : -1;
  if (n < 0 || !PyTuple_Check(hulls) || PyTuple_GET_SIZE(hulls) != n || !PyTuple_Check(downs) ||
      PyTuple_GET_SIZE(downs) != n || !PyTuple_Check(heights) ||
      PyTuple_GET_SIZE(heights) != n || !PyTuple_Check(bare) || PyTuple_GET_SIZE(bare) != n) {
    PyErr_SetString(PyExc_TypeError, "_tick.waterline: expected five tuples, one item a hull");
    return NULL;
  }
  for (Py_ssize_t i = 0; i < n; i++) {
    Py_buffer view;
    const int got = uwoc_float64(PyTuple_GET_ITEM(rows_, i), &view, 0);
    if (got <= 0) {
      if (got < 0) PyErr_SetString(PyExc_ValueError, "_tick.waterline: expected float64 rows");
      return NULL;
    }
    const int three_ = view.len >= 3 * (Py_ssize_t)sizeof(double);
    const double z = three_ ? ((const double*)view.buf)[2] : 0.0;
    PyBuffer_Release(&view);
    if (!three_) {
      PyErr_SetString(PyExc_ValueError, "_tick.waterline: a row of fewer than 3");
      return NULL;
    }
    double down, height, held;
    PyObject* fraction_obj = PyObject_GetAttr(PyTuple_GET_ITEM(hulls, i), s_fraction);
    if (fraction_obj == NULL) return NULL;
    const int ok = as_double(fraction_obj, &held);
    Py_DECREF(fraction_obj);
    const int no_surface = ok ? PyObject_IsTrue(PyTuple_GET_ITEM(bare, i)) : -1;
    if (!ok || no_surface < 0 || !as_double(PyTuple_GET_ITEM(downs, i), &down) ||
        !as_double(PyTuple_GET_ITEM(heights, i), &height))
      return NULL;
    const double bottom = z - down;
    double fraction = (surface - bottom) / height;
    fraction = fraction > 0.0 ? fraction : 0.0;
    fraction = fraction < 1.0 ? fraction : 1.0;
    if (fraction != held || (fraction <= 0.0 && no_surface) || z < 0.0) Py_RETURN_FALSE;
  }
  Py_RETURN_TRUE;
}

/* waves(pos, wind, wrench, xfrc, terms, t): see the module's docstring. terms (height,
   wave period, direction (deg), k, depth, current x, y, z). */
static PyObject* waves(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  double t, p[8];
  Py_buffer v[4];
  if (!drift_args(args, nargs, "waves", 8, p, &t, v, 1,
                  "pos and wind of 3, wrench and xfrc of 6"))
    return NULL;
  PyObject* result;
  {
    const double* pos = v[0].buf;
    double *wind = v[1].buf, *wrench = v[2].buf, *xfrc = v[3].buf;
    double u[3];
    if (wave_velocity(p, pos, t, u)) {
      /* WavesDrift.apply: no force of its own, the medium's velocity */
      wrench[0] = wrench[1] = wrench[2] = 0.0;
      for (int i = 0; i < 3; i++) wind[i] = p[5 + i] + u[i];
      for (int i = 0; i < 6; i++) xfrc[i] = wrench[i];
      result = Py_NewRef(Py_True);
    } else { /* CPython's math raises or returns what the reference then computes */
      result = Py_NewRef(Py_False);
    }
  }
  for (int i = 0; i < 4; i++) PyBuffer_Release(&v[i]);
  return result;
}

/* A row cursor (rows): its first member is the row's held buffer, so that the capsule reads as
   one (UWOC_HELD, uwoc_float64 copies it); `whole` owns the trace's export. */
typedef struct {
  Py_buffer row;
  Py_buffer whole;
  Py_ssize_t n_rows, n_columns;
  Py_ssize_t shape, stride; /* the row's, for row.shape and row.strides */
} Cursor;

static void cursor_free(PyObject* capsule) {
  Cursor* cursor = (Cursor*)PyCapsule_GetPointer(capsule, UWOC_HELD);
  if (cursor == NULL) return;
  PyBuffer_Release(&cursor->whole);
  PyMem_Free(cursor);
}

static PyObject* rows(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  (void)self;
  if (nargs != 1) {
    PyErr_Format(PyExc_TypeError, "_tick.rows: expected 1 argument, got %zd", nargs);
    return NULL;
  }
  if (PyCapsule_CheckExact(args[0])) {
    PyErr_SetString(PyExc_TypeError, "_tick.rows: expected an array, got a held buffer");
    return NULL;
  }
  Cursor* cursor = (Cursor*)PyMem_Calloc(1, sizeof(Cursor));
  if (cursor == NULL) return PyErr_NoMemory();
  const int got = uwoc_float64(args[0], &cursor->whole, 1);
  if (got <= 0 || cursor->whole.ndim != 2) {
    if (got > 0) PyBuffer_Release(&cursor->whole);
    PyMem_Free(cursor);
    if (got != 0 || !PyErr_Occurred())
      PyErr_SetString(PyExc_ValueError, "_tick.rows: expected a writable 2-D float64 array");
    return NULL;
  }
  cursor->n_rows = cursor->whole.shape[0];
  cursor->n_columns = cursor->whole.shape[1];
  cursor->shape = cursor->n_columns;
  cursor->stride = (Py_ssize_t)sizeof(double);
  cursor->row = cursor->whole;
  cursor->row.obj = NULL; /* the export is whole's */
  cursor->row.len = cursor->n_columns * (Py_ssize_t)sizeof(double);
  cursor->row.ndim = 1;
  cursor->row.shape = &cursor->shape;
  cursor->row.strides = &cursor->stride;
  cursor->row.suboffsets = NULL;
  PyObject* capsule = PyCapsule_New(cursor, UWOC_HELD, cursor_free);
  if (capsule == NULL) {
    PyBuffer_Release(&cursor->whole);
    PyMem_Free(cursor);
  }
  return capsule;
}

/* seek(cursor, k): the cursor onto row k of its trace (0 <= k < its rows). */
static PyObject* seek(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  (void)self;
  if (nargs != 2) {
    PyErr_Format(PyExc_TypeError, "_tick.seek: expected 2 arguments, got %zd", nargs);
    return NULL;
  }
  if (!PyCapsule_CheckExact(args[0]) || PyCapsule_GetDestructor(args[0]) != cursor_free) {
    PyErr_SetString(PyExc_TypeError, "_tick.seek: expected a row cursor (_tick.rows)");
    return NULL;
  }
  Cursor* cursor = (Cursor*)PyCapsule_GetPointer(args[0], UWOC_HELD);
  if (cursor == NULL) return NULL;
  const Py_ssize_t k = PyLong_AsSsize_t(args[1]);
  if (k == -1 && PyErr_Occurred()) return NULL;
  if (k < 0 || k >= cursor->n_rows) {
    PyErr_Format(PyExc_IndexError, "_tick.seek: row %zd outside a trace of %zd", k,
                 cursor->n_rows);
    return NULL;
  }
  cursor->row.buf = (char*)cursor->whole.buf + k * cursor->row.len;
  Py_RETURN_NONE;
}

static PyObject* take(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  (void)self;
  if (nargs != 2) {
    PyErr_Format(PyExc_TypeError, "_tick.take: expected 2 arguments, got %zd", nargs);
    return NULL;
  }
  if (!PyTuple_CheckExact(args[1])) {
    PyErr_SetString(PyExc_TypeError, "_tick.take: index must be a tuple of ints");
    return NULL;
  }
  Py_buffer view;
  const int got = uwoc_float64(args[0], &view, 0);
  if (got <= 0) {
    if (got < 0) PyErr_SetString(PyExc_ValueError, "_tick.take: expected a float64 row");
    return NULL;
  }
  const double* row = (const double*)view.buf;
  const Py_ssize_t length = view.len / (Py_ssize_t)sizeof(double);
  const Py_ssize_t count = PyTuple_GET_SIZE(args[1]);
  PyObject* result = PyList_New(count);
  for (Py_ssize_t i = 0; i < count && result != NULL; i++) {
    const Py_ssize_t at = PyLong_AsSsize_t(PyTuple_GET_ITEM(args[1], i));
    PyObject* item = NULL;
    if (at == -1 && PyErr_Occurred()) {
    } else if (at < 0 || at >= length) {
      PyErr_Format(PyExc_IndexError, "_tick.take: index %zd outside a row of %zd", at, length);
    } else {
      item = PyFloat_FromDouble(row[at]);
    }
    if (item == NULL) {
      Py_CLEAR(result);
    } else {
      PyList_SET_ITEM(result, i, item);
    }
  }
  PyBuffer_Release(&view);
  return result;
}

/* end_tick(end, bound, k, row): End.tick (sim/end.py) whole on its steady path, an end
   with a gimbal and one detector (no data detector beside it), its Python reference's steps
   in its order: the quadrants' unit noises of row k (their list), the channel's geometry
   (its compiled sight and, with no aperture ring and no bubble in the scene, Channel._seen's
   response and clear fraction: a bare photodiode's rho from its cos_half_fov, another
   optics' respond; else Channel._seen or Channel.geometry as written), the fading and the
   unit noise of row k, the compiled measurement (or, where it gives None, Channel.measure
   on that Geometry), the in-view level (the run's, or the sigmas times the chain's floor),
   in view, the measurement's, in view's and the link's columns into row (the link's
   compiled columns, or link_values(*link_state(...)) where they give None, on the
   measurement End._quadrant_railed judges at or above a quadrant data receiver's rail
   power), then steer_whole. bound: End._bind_tick's tuple (E_* below). Returns the Measurement. */
enum {
  E_SIGHT, E_SEEN, E_GEOMETRY, E_RING_EMPTY, E_CHANNEL, E_BARE_COS, E_RESPOND, E_RESPONSE,
  E_MEASURE, E_MEASURE_PY, E_GEOMETRY_T, E_UNIT, E_FADING, E_QNOISE, E_VIEW_V, E_SIGMAS,
  E_FLOOR, E_JUDGES, E_COLUMNS, E_LINK, E_LINK_STATE, E_LINK_VALUES, E_ROW_INDEX,
  E_VIEW_INDEX, E_WHOLE, E_RAIL_W, E_RAILED, E_N
};

/* Measurement's fields that End.tick reads. */
enum { M_SIGNAL = 1, M_THETA = 4, M_LOS = 8, M_POWER = 10, M_ALL = 17 };

static PyObject* s_spheres;
static PyObject* s_size;
static PyObject* s_quadrants;

/* v[k] of a held float64 buffer of n doubles a row (n = 1: the item), as a new float, or the
   n floats of row k as a new list: NULL with an error outside it. */
static PyObject* held_row(PyObject* held, Py_ssize_t k, Py_ssize_t n, int as_list) {
  Py_buffer view;
  const int got = uwoc_float64(held, &view, 0);
  if (got <= 0) {
    if (got < 0) PyErr_SetString(PyExc_ValueError, "_tick.end_tick: expected float64 draws");
    return NULL;
  }
  const Py_ssize_t length = view.len / (Py_ssize_t)sizeof(double);
  const double* v = (const double*)view.buf;
  PyObject* result = NULL;
  if (k < 0 || (k + 1) * n > length) {
    PyErr_Format(PyExc_IndexError, "_tick.end_tick: row %zd outside the run's draws", k);
  } else if (!as_list) {
    result = PyFloat_FromDouble(v[k]);
  } else {
    result = float_tuple(v + k * n, (int)n, 1);
  }
  PyBuffer_Release(&view);
  return result;
}

static PyObject* end_tick_body(PyObject* self, PyObject* const* args, Kept* kept) {
  PyObject *end = args[0], *bound = args[1], *k = args[2], *row = args[3];
  if (!PyTuple_CheckExact(bound) || PyTuple_GET_SIZE(bound) != E_N) {
    PyErr_SetString(PyExc_TypeError, "_tick.end_tick: expected End's tick tuple");
    return NULL;
  }
  PyObject* const* b = &PyTuple_GET_ITEM(bound, 0);
  const Py_ssize_t k_now = PyLong_AsSsize_t(k);
  if (k_now == -1 && PyErr_Occurred()) return NULL;
  /* quadrant = self.quadrant_noise[k].tolist() */
  PyObject* quadrant = Py_None;
  if (b[E_QNOISE] != Py_None) {
    quadrant = keep(kept, held_row(b[E_QNOISE], k_now, 4, 1));
    if (quadrant == NULL) return NULL;
  }
  /* geometry = self.channel.geometry() */
  PyObject* g[7] = {NULL}; /* distance, cos theta, cos off, pan, tilt, response, clear */
  PyObject* geometry = NULL;
  PyObject* got = Py_None;
  if (b[E_SIGHT] != Py_None) {
    got = keep(kept, PyObject_CallNoArgs(b[E_SIGHT]));
    if (got == NULL) return NULL;
  }
  if (got != Py_None) {
    PyObject* s[8];
    if (!unpack_kept(kept, got, 8, s)) return NULL;
    int fast = b[E_RING_EMPTY] == Py_True && s[7] != Py_None;
    int geoms_clear = 0;
    if (fast) {
      geoms_clear = PyObject_IsTrue(s[7]);
      if (geoms_clear < 0) return NULL;
    }
    if (fast && geoms_clear) { /* the bubbles: none in the scene, or Channel._seen tests them */
      PyObject* spheres = keep(kept, PyObject_GetAttr(b[E_CHANNEL], s_spheres));
      if (spheres == NULL) return NULL;
      PyObject* pair[2];
      if (!unpack_kept(kept, spheres, 2, pair)) return NULL;
      PyObject* size = keep(kept, PyObject_GetAttr(pair[1], s_size));
      if (size == NULL) return NULL;
      const int any = PyObject_IsTrue(size);
      if (any < 0) return NULL;
      fast = !any;
    }
    if (fast) {
      PyObject* resp;
      if (b[E_BARE_COS] != Py_None) { /* BarePhotodiode.respond */
        double vz, cos_half;
        if (!as_double(s[2], &vz) || !as_double(b[E_BARE_COS], &cos_half)) return NULL;
        PyObject* rho = vz >= cos_half ? s[2] : float_of(kept, 0.0);
        PyObject* nan = float_of(kept, Py_NAN);
        if (rho == NULL || nan == NULL) return NULL;
        PyObject* four = keep(kept, PyTuple_Pack(4, nan, nan, nan, nan));
        PyObject* fields = four == NULL ? NULL : keep(kept, PyTuple_Pack(4, rho, nan, nan,
                                                                         four));
        PyObject* packed = fields == NULL ? NULL : keep(kept, PyTuple_Pack(1, fields));
        if (packed == NULL) return NULL;
        resp = keep(kept, PyTuple_Type.tp_new((PyTypeObject*)b[E_RESPONSE], packed, NULL));
      } else {
        PyObject* const ra[3] = {s[5], s[6], s[2]};
        resp = keep(kept, PyObject_Vectorcall(b[E_RESPOND], ra, 3, NULL));
      }
      PyObject* clear = float_of(kept, geoms_clear ? 1.0 : 0.0);
      if (resp == NULL || clear == NULL) return NULL;
      for (int i = 0; i < 5; i++) g[i] = s[i]; /* distance, the cosines, pan, tilt */
      g[5] = resp;
      g[6] = clear;
    } else {
      geometry = keep(kept, PyObject_Vectorcall(b[E_SEEN], s, 8, NULL));
      if (geometry == NULL) return NULL;
    }
  } else {
    geometry = keep(kept, PyObject_CallNoArgs(b[E_GEOMETRY]));
    if (geometry == NULL) return NULL;
  }
  if (geometry != NULL && !unpack_kept(kept, geometry, 7, g)) return NULL;
  /* the Geometry itself, made where the measurement's or the rail's Python needs it */
#define GEOMETRY_MADE()                                                                    \
  if (geometry == NULL) {                                                                  \
    PyObject* fields = keep(kept, PyTuple_New(7));                                         \
    if (fields == NULL) return NULL;                                                       \
    for (int i = 0; i < 7; i++) PyTuple_SET_ITEM(fields, i, Py_NewRef(g[i]));              \
    PyObject* packed = keep(kept, PyTuple_Pack(1, fields));                                \
    if (packed == NULL) return NULL;                                                       \
    geometry = keep(kept, PyTuple_Type.tp_new((PyTypeObject*)b[E_GEOMETRY_T], packed,      \
                                              NULL));                                      \
    if (geometry == NULL) return NULL;                                                     \
  }
  /* fading = self.fading.item(k); the measurement */
  PyObject* fading = keep(kept, held_row(b[E_FADING], k_now, 1, 0));
  PyObject* unit = fading == NULL ? NULL : keep(kept, held_row(b[E_UNIT], k_now, 1, 0));
  if (unit == NULL) return NULL;
  PyObject* meas = Py_None;
  if (b[E_MEASURE] != Py_None) {
    PyObject* fraction = keep(kept, PyObject_GetAttr(g[5], s_fraction));
    PyObject* quadrants = fraction == NULL ? NULL : keep(kept, PyObject_GetAttr(g[5],
                                                                               s_quadrants));
    if (quadrants == NULL) return NULL;
    PyObject* const ma[11] = {g[0], g[1], g[2], g[3], g[4], fraction, g[6], fading, unit,
                              quadrants, quadrant};
    meas = keep(kept, PyObject_Vectorcall(b[E_MEASURE], ma, 11, NULL));
    if (meas == NULL) return NULL;
  }
  if (meas == Py_None) { /* Channel.measure on this Geometry */
    GEOMETRY_MADE()
    PyObject* const ma[4] = {unit, fading, quadrant, geometry};
    meas = keep(kept, PyObject_Vectorcall(b[E_MEASURE_PY], ma, 4, NULL));
    if (meas == NULL) return NULL;
  }
  if (!PyTuple_Check(meas) || PyTuple_GET_SIZE(meas) != M_ALL) {
    PyErr_SetString(PyExc_TypeError, "_tick.end_tick: expected a Measurement");
    return NULL;
  }
  /* in view: above the run's level, or the sigmas times the chain's floor */
  PyObject* view_v = b[E_VIEW_V];
  if (view_v == Py_None) {
    PyObject* floor = keep(kept, PyObject_CallNoArgs(b[E_FLOOR]));
    view_v = floor == NULL ? NULL : keep(kept, PyNumber_Multiply(b[E_SIGMAS], floor));
    if (view_v == NULL) return NULL;
  }
  PyObject* in_view = PyTuple_GET_ITEM(meas, M_LOS);
  const int los = PyObject_IsTrue(in_view);
  if (los < 0) return NULL;
  if (los) {
    in_view = keep(kept, PyObject_RichCompare(PyTuple_GET_ITEM(meas, M_SIGNAL), view_v, Py_GE));
    if (in_view == NULL) return NULL;
  }
  const int seen = PyObject_IsTrue(in_view);
  if (seen < 0) return NULL;
  /* the measurement, in view and (judged) the link's columns: one write */
  double v[M_ALL + 6];
  for (int i = 0; i < M_ALL; i++)
    if (!as_double(PyTuple_GET_ITEM(meas, i), &v[i])) return NULL;
  v[M_ALL] = seen ? 1.0 : 0.0;
  Py_ssize_t n = M_ALL + 1;
  const int judges = PyObject_IsTrue(b[E_JUDGES]);
  if (judges < 0) return NULL;
  if (judges) {
    /* a quadrant data receiver with a rail: at or above its power, End._quadrant_railed */
    PyObject* judged = meas;
    if (b[E_RAIL_W] != Py_None) {
      const int railed = PyObject_RichCompareBool(PyTuple_GET_ITEM(meas, M_POWER),
                                                  b[E_RAIL_W], Py_GE);
      if (railed < 0) return NULL;
      if (railed) {
        GEOMETRY_MADE()
        PyObject* const qa[2] = {meas, geometry};
        judged = keep(kept, PyObject_Vectorcall(b[E_RAILED], qa, 2, NULL));
        if (judged == NULL) return NULL;
        if (!PyTuple_Check(judged) || PyTuple_GET_SIZE(judged) != M_ALL) {
          PyErr_SetString(PyExc_TypeError, "_tick.end_tick: expected a Measurement");
          return NULL;
        }
      }
    }
    PyObject* columns = Py_None;
    if (b[E_COLUMNS] != Py_None) {
      PyObject* const ca[4] = {PyTuple_GET_ITEM(judged, M_POWER),
                               PyTuple_GET_ITEM(judged, M_LOS), in_view,
                               PyTuple_GET_ITEM(judged, M_SATURATED)};
      columns = keep(kept, PyObject_Vectorcall(b[E_COLUMNS], ca, 4, NULL));
      if (columns == NULL) return NULL;
    }
    if (columns == Py_None) {
      PyObject* const la[3] = {b[E_LINK], judged, in_view};
      PyObject* state = keep(kept, PyObject_Vectorcall(b[E_LINK_STATE], la, 3, NULL));
      PyObject* sv[2];
      if (state == NULL || !unpack_kept(kept, state, 2, sv)) return NULL;
      columns = keep(kept, PyObject_Vectorcall(b[E_LINK_VALUES], sv, 2, NULL));
      if (columns == NULL) return NULL;
    }
    PyObject* five[5];
    if (!unpack_kept(kept, columns, 5, five)) return NULL;
    for (int i = 0; i < 5; i++)
      if (!as_double(five[i], &v[n++])) return NULL;
  }
#undef GEOMETRY_MADE
  if (!put_doubles(row, judges ? b[E_ROW_INDEX] : b[E_VIEW_INDEX], v, n)) return NULL;
  /* the steering */
  PyObject* const sa[6] = {end, b[E_WHOLE], k, row, meas, view_v};
  Kept steer_kept = {{NULL}, 0};
  PyObject* steered = steer_whole_body(self, sa, &steer_kept);
  for (int i = 0; i < steer_kept.n; i++) Py_DECREF(steer_kept.refs[i]);
  if (steered == NULL) return NULL;
  Py_DECREF(steered);
  return Py_NewRef(meas);
}

static PyObject* end_tick(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 4) {
    PyErr_Format(PyExc_TypeError, "_tick.end_tick: expected 4 arguments, got %zd", nargs);
    return NULL;
  }
  Kept kept = {{NULL}, 0};
  PyObject* result = end_tick_body(self, args, &kept);
  for (int i = 0; i < kept.n; i++) Py_DECREF(kept.refs[i]);
  return result;
}

/* loop_tick(loop, bound): ClosedLoop._tick (sim/loop.py) whole, its Python reference's
   steps in its order: the hooks before; _check_stable (MuJoCo's unstable warnings' counts
   and its time read from MjData itself; where one is set or the time is not finite or went
   back, the reference's _check_stable, which raises); _control_period (the row cursor moved
   onto row k, the waterline's compiled steady period or Waterline.tick, each end's tick:
   end_tick where the end has bound it and no action replaces its controllers, else its
   tick; the downlink's emission angle; the drift's and the station's compiled stages or
   their apply; the occluders' update and the channels' bubbles; the row's time, positions
   and hulls' attitudes; the trace's rows); the row's compiled check (else the reference's
   _check_row, which raises); the hooks after. An exception is kept in loop.error, as the
   reference's except does. False, having done nothing, where the reference must run the
   tick: a timer on the loop; True otherwise. bound: ClosedLoop._bind_tick's tuple (L_*). */
enum {
  L_ADDRESS, L_DATA, L_NBODY, L_TX_BODY, L_RX_BODY, L_PERIOD, L_UNSTABLE, L_WATERLINE,
  L_WATER_TICK, L_RECEIVER, L_TRANSMITTER, L_EMISSION, L_DISTURBANCE, L_SWAY, L_STATION,
  L_STATION_STAGE, L_OCCLUDERS, L_CHANNELS, L_TIME_POSITION, L_HULLS, L_CHECKED,
  L_CHECK_INDEX, L_HUGE, L_TURN_LIMIT, L_N
};

double uwoc_data_time(uintptr_t address);
int uwoc_data_warning(uintptr_t address, int i);
const double* uwoc_data_xpos(uintptr_t address);
int uwoc_n_warning(void);

static PyObject* s_error;
static PyObject* s_trace;
static PyObject* s_rows;
static PyObject* s_data;
static PyObject* s_rows_;
static PyObject* s_cursor;
static PyObject* s_before_tick;
static PyObject* s_after_tick;
static PyObject* s_timer;
static PyObject* s_last_row;
static PyObject* s_check_stable;
static PyObject* s_control_period;
static PyObject* s_check_row;
static PyObject* s_tick_bound;
static PyObject* s_action;
static PyObject* s_rows_of;
static PyObject* s_steady;
static PyObject* s_surface;
static PyObject* s_steady_args;
static PyObject* s_active;
static PyObject* s_apply;
static PyObject* s_update;
static PyObject* s_plumes;

static int loop_names(void) {
  struct { PyObject** slot; const char* name; } names[] = {
      {&s_error, "error"}, {&s_trace, "trace"}, {&s_rows, "rows"}, {&s_data, "data"},
      {&s_rows_, "_rows"}, {&s_cursor, "cursor"}, {&s_before_tick, "before_tick"},
      {&s_after_tick, "after_tick"}, {&s_timer, "timer"}, {&s_last_row, "_last_row"},
      {&s_check_stable, "_check_stable"}, {&s_control_period, "_control_period"},
      {&s_check_row, "_check_row"}, {&s_tick_bound, "_tick_bound"}, {&s_action, "action"},
      {&s_rows_of, "_rows_of"}, {&s_steady, "steady"}, {&s_surface, "surface"},
      {&s_steady_args, "_steady_args"}, {&s_active, "active"}, {&s_apply, "apply"},
      {&s_update, "update"}, {&s_plumes, "plumes"}, {&s_spheres, "spheres"},
      {&s_size, "size"}, {&s_quadrants, "quadrants"}};
  for (size_t i = 0; i < sizeof(names) / sizeof(names[0]); i++) {
    *names[i].slot = PyUnicode_InternFromString(names[i].name);
    if (*names[i].slot == NULL) return 0;
  }
  return 1;
}

/* for hook in hooks: hook(loop, k) */
static int run_hooks(PyObject* hooks, PyObject* loop, PyObject* k) {
  if (PyList_CheckExact(hooks) && PyList_GET_SIZE(hooks) == 0) return 1;
  PyObject* it = PyObject_GetIter(hooks);
  if (it == NULL) return 0;
  PyObject* hook;
  while ((hook = PyIter_Next(it)) != NULL) {
    PyObject* const ha[2] = {loop, k};
    PyObject* done = PyObject_Vectorcall(hook, ha, 2, NULL);
    Py_DECREF(hook);
    if (done == NULL) {
      Py_DECREF(it);
      return 0;
    }
    Py_DECREF(done);
  }
  Py_DECREF(it);
  return !PyErr_Occurred();
}

/* An end's tick: end_tick where it has bound it and no action replaces its controllers, else
   end.tick(k, row) as written. A new reference to its Measurement. */
static PyObject* tick_end(PyObject* self, PyObject* end, PyObject* k, PyObject* row) {
  PyObject* bound = PyObject_GetAttr(end, s_tick_bound);
  if (bound == NULL) return NULL;
  if (bound != Py_None) {
    PyObject* action = PyObject_GetAttr(end, s_action);
    if (action == NULL) {
      Py_DECREF(bound);
      return NULL;
    }
    const int free_ = action == Py_None;
    Py_DECREF(action);
    if (free_) {
      PyObject* const ea[4] = {end, bound, k, row};
      Kept kept = {{NULL}, 0};
      PyObject* meas = end_tick_body(self, ea, &kept);
      for (int i = 0; i < kept.n; i++) Py_DECREF(kept.refs[i]);
      Py_DECREF(bound);
      return meas;
    }
  }
  Py_DECREF(bound);
  PyObject* const ta[3] = {end, k, row};
  return PyObject_VectorcallMethod(s_tick, ta, 3 | PY_VECTORCALL_ARGUMENTS_OFFSET, NULL);
}

/* obj.active's truth: 1, 0, or -1 with an error. */
static int is_active(PyObject* obj) {
  PyObject* active = PyObject_GetAttr(obj, s_active);
  if (active == NULL) return -1;
  const int on = PyObject_IsTrue(active);
  Py_DECREF(active);
  return on;
}

/* stage(t) is False (the Python's apply must run), or no stage: 1; 0; -1 with an error. */
static int stage_left(PyObject* stage, PyObject* t) {
  if (stage == Py_None) return 1;
  PyObject* done = PyObject_Vectorcall(stage, &t, 1, NULL);
  if (done == NULL) return -1;
  const int left = done == Py_False;
  Py_DECREF(done);
  return left;
}

/* obj.apply(k, t, data) */
static int apply_(PyObject* obj, PyObject* k, PyObject* t, PyObject* data) {
  PyObject* const aa[4] = {obj, k, t, data};
  PyObject* done = PyObject_VectorcallMethod(s_apply, aa, 4 | PY_VECTORCALL_ARGUMENTS_OFFSET,
                                             NULL);
  if (done == NULL) return 0;
  Py_DECREF(done);
  return 1;
}

/* _control_period's steps after the row cursor is on row k: the row written, trace.rows
   k + 1; 1, or 0 with an error. */
static int control_period(PyObject* self, PyObject* const* b, PyObject* trace, PyObject* k,
                          Py_ssize_t k_now, PyObject* row, double time_s, uintptr_t address) {
  double period;
  if (!as_double(b[L_PERIOD], &period)) return 0;
  PyObject* t = PyFloat_FromDouble((double)k_now * period); /* k * self.period_s */
  if (t == NULL) return 0;
  int ok = 1;
  /* self.waterline.tick(self._data, k * self.period_s): its steady period, compiled */
  {
    PyObject* w = b[L_WATERLINE];
    int done = 0;
    PyObject* rows_of = PyObject_GetAttr(w, s_rows_of);
    PyObject* steady = rows_of == NULL ? NULL : PyObject_GetAttr(w, s_steady);
    ok = steady != NULL;
    if (ok && rows_of == b[L_DATA] && steady != Py_None) {
      PyObject* surface = PyObject_GetAttr(w, s_surface);
      PyObject* sargs = surface == NULL ? NULL : PyObject_GetAttr(w, s_steady_args);
      ok = sargs != NULL;
      if (ok && PyTuple_CheckExact(sargs) && PyTuple_GET_SIZE(sargs) == 5) {
        PyObject* wa[6] = {surface};
        for (int i = 0; i < 5; i++) wa[1 + i] = PyTuple_GET_ITEM(sargs, i);
        PyObject* held = PyObject_Vectorcall(steady, wa, 6, NULL);
        ok = held != NULL && (done = PyObject_IsTrue(held)) >= 0;
        Py_XDECREF(held);
      }
      Py_XDECREF(sargs);
      Py_XDECREF(surface);
    }
    Py_XDECREF(steady);
    Py_XDECREF(rows_of);
    if (ok && !done) {
      PyObject* const wa[2] = {b[L_DATA], t};
      PyObject* r = PyObject_Vectorcall(b[L_WATER_TICK], wa, 2, NULL);
      ok = r != NULL;
      Py_XDECREF(r);
    }
  }
  /* each end's tick */
  PyObject* meas = ok ? tick_end(self, b[L_RECEIVER], k, row) : NULL;
  ok = meas != NULL;
  if (ok && b[L_TRANSMITTER] != Py_None) {
    PyObject* up = tick_end(self, b[L_TRANSMITTER], k, row);
    ok = up != NULL;
    Py_XDECREF(up);
    double theta;
    ok = ok && PyTuple_Check(meas) && PyTuple_GET_SIZE(meas) > M_THETA &&
         as_double(PyTuple_GET_ITEM(meas, M_THETA), &theta) &&
         put_doubles(row, b[L_EMISSION], &theta, 1);
    if (!ok && !PyErr_Occurred())
      PyErr_SetString(PyExc_TypeError, "_tick.loop_tick: expected a Measurement");
  }
  Py_XDECREF(meas);
  /* the drift and the station */
  if (ok) {
    const int drifting = is_active(b[L_DISTURBANCE]);
    ok = drifting >= 0;
    if (ok && (drifting || b[L_STATION] != Py_None)) {
      const int left = stage_left(b[L_SWAY], t);
      ok = left >= 0;
      if (ok && left) {
        const int active = is_active(b[L_DISTURBANCE]);
        ok = active >= 0 && (!active || apply_(b[L_DISTURBANCE], k, t, b[L_DATA]));
      }
      if (ok && b[L_STATION] != Py_None) {
        const int left_ = stage_left(b[L_STATION_STAGE], t);
        ok = left_ >= 0 && (!left_ || apply_(b[L_STATION], k, t, b[L_DATA]));
      }
    }
  }
  /* the occluders, for the next ray cast */
  if (ok) {
    const int active = is_active(b[L_OCCLUDERS]);
    ok = active >= 0;
    if (ok && active) {
      PyObject* next_t = PyFloat_FromDouble((double)(k_now + 1) * period);
      PyObject* const ua[3] = {b[L_OCCLUDERS], next_t, b[L_DATA]};
      PyObject* r = next_t == NULL ? NULL : PyObject_VectorcallMethod(
          s_update, ua, 3 | PY_VECTORCALL_ARGUMENTS_OFFSET, NULL);
      Py_XDECREF(next_t);
      ok = r != NULL;
      Py_XDECREF(r);
      PyObject* plumes = ok ? PyObject_GetAttr(b[L_OCCLUDERS], s_plumes) : NULL;
      const int any = plumes == NULL ? -1 : PyObject_IsTrue(plumes);
      Py_XDECREF(plumes);
      ok = any >= 0;
      if (ok && any) {
        PyObject* it = PyObject_GetIter(b[L_CHANNELS]);
        PyObject* channel;
        ok = it != NULL;
        while (ok && (channel = PyIter_Next(it)) != NULL) {
          PyObject* spheres = PyObject_GetAttr(b[L_OCCLUDERS], s_spheres);
          ok = spheres != NULL && PyObject_SetAttr(channel, s_spheres, spheres) == 0;
          Py_XDECREF(spheres);
          Py_DECREF(channel);
        }
        ok = ok && !PyErr_Occurred();
        Py_XDECREF(it);
      }
    }
  }
  Py_DECREF(t);
  if (!ok) return 0;
  /* the row's time and the hulls' positions, then their attitudes */
  const Py_ssize_t tx = PyLong_AsSsize_t(b[L_TX_BODY]), rx = PyLong_AsSsize_t(b[L_RX_BODY]),
                   nbody = PyLong_AsSsize_t(b[L_NBODY]);
  if (PyErr_Occurred()) return 0;
  if (tx < 0 || tx >= nbody || rx < 0 || rx >= nbody) {
    PyErr_SetString(PyExc_IndexError, "_tick.loop_tick: a body outside the model");
    return 0;
  }
  const double* xpos = uwoc_data_xpos(address);
  const double tp[7] = {time_s, xpos[3 * tx], xpos[3 * tx + 1], xpos[3 * tx + 2],
                        xpos[3 * rx], xpos[3 * rx + 1], xpos[3 * rx + 2]};
  if (!put_doubles(row, b[L_TIME_POSITION], tp, 7)) return 0;
  PyObject* hulls = b[L_HULLS];
  if (!PyTuple_CheckExact(hulls)) {
    PyErr_SetString(PyExc_TypeError, "_tick.loop_tick: expected a tuple of hulls");
    return 0;
  }
  for (Py_ssize_t i = 0; i < PyTuple_GET_SIZE(hulls); i++) {
    PyObject* hull = PyTuple_GET_ITEM(hulls, i);
    if (!PyTuple_CheckExact(hull) || PyTuple_GET_SIZE(hull) != 3) {
      PyErr_SetString(PyExc_TypeError, "_tick.loop_tick: a hull's (quat, omega, columns)");
      return 0;
    }
    PyObject* const aa[4] = {row, PyTuple_GET_ITEM(hull, 2), PyTuple_GET_ITEM(hull, 0),
                             PyTuple_GET_ITEM(hull, 1)};
    PyObject* r = attitude(self, aa, 4);
    if (r == NULL) return 0;
    Py_DECREF(r);
  }
  PyObject* next = PyLong_FromSsize_t(k_now + 1);
  if (next == NULL) return 0;
  ok = PyObject_SetAttr(trace, s_rows, next) == 0;
  Py_DECREF(next);
  return ok;
}

/* The tick's steps inside the reference's try: 1, or 0 with an error (kept by the caller). */
static int loop_tick_body(PyObject* self, PyObject* loop, PyObject* const* b, PyObject* trace,
                          PyObject* k, Py_ssize_t k_now) {
  PyObject* hooks = PyObject_GetAttr(loop, s_before_tick);
  int ok = hooks != NULL && run_hooks(hooks, loop, k);
  Py_XDECREF(hooks);
  if (!ok) return 0;
  /* _check_stable */
  const uintptr_t address = (uintptr_t)PyLong_AsVoidPtr(b[L_ADDRESS]);
  if (PyErr_Occurred()) return 0;
  PyObject* unstable = b[L_UNSTABLE];
  if (!PyTuple_CheckExact(unstable)) {
    PyErr_SetString(PyExc_TypeError, "_tick.loop_tick: expected the warnings' tuple");
    return 0;
  }
  int stable = 1;
  for (Py_ssize_t i = 0; i < PyTuple_GET_SIZE(unstable); i++) {
    const long w = PyLong_AsLong(PyTuple_GET_ITEM(unstable, i));
    if (w == -1 && PyErr_Occurred()) return 0;
    if (w < 0 || w >= uwoc_n_warning()) {
      PyErr_SetString(PyExc_IndexError, "_tick.loop_tick: a warning outside MuJoCo's");
      return 0;
    }
    if (uwoc_data_warning(address, (int)w)) stable = 0;
  }
  const double time_s = uwoc_data_time(address);
  if (stable) {
    PyObject* last = PyObject_GetAttr(loop, s_last_row);
    double last_t;
    ok = last != NULL && PyTuple_Check(last) && PyTuple_GET_SIZE(last) == 2 &&
         as_double(PyTuple_GET_ITEM(last, 0), &last_t);
    Py_XDECREF(last);
    if (!ok) {
      if (!PyErr_Occurred())
        PyErr_SetString(PyExc_TypeError, "_tick.loop_tick: the last row's pair");
      return 0;
    }
    stable = isfinite(time_s) && !(time_s < last_t);
  }
  if (!stable) { /* the reference raises (or, were it not to, gives the time) */
    PyObject* got = PyObject_CallMethodNoArgs(loop, s_check_stable);
    if (got == NULL) return 0;
    Py_DECREF(got);
    PyErr_SetString(PyExc_RuntimeError, "_tick.loop_tick: _check_stable passed an unstable "
                                        "state");
    return 0;
  }
  /* _control_period: the row cursor on row k, or the reference where it is not the trace's */
  PyObject* data = PyObject_GetAttr(trace, s_data);
  PyObject* rows = data == NULL ? NULL : PyObject_GetAttr(loop, s_rows_);
  PyObject* rows_data = rows == NULL ? NULL : PyObject_GetAttr(rows, s_data);
  PyObject* cursor = rows_data == NULL ? NULL : PyObject_GetAttr(rows, s_cursor);
  ok = cursor != NULL;
  PyObject* row = NULL;
  if (ok && rows_data == data && cursor != Py_None) {
    PyObject* const sa[2] = {cursor, k};
    PyObject* r = seek(self, sa, 2);
    ok = r != NULL && control_period(self, b, trace, k, k_now, cursor, time_s, address);
    Py_XDECREF(r);
    if (ok) row = Py_NewRef(cursor);
  } else if (ok) {
    PyObject* time_obj = PyFloat_FromDouble(time_s);
    row = time_obj == NULL ? NULL : PyObject_CallMethodOneArg(loop, s_control_period, time_obj);
    Py_XDECREF(time_obj);
    ok = row != NULL;
  }
  Py_XDECREF(cursor);
  Py_XDECREF(rows_data);
  Py_XDECREF(rows);
  Py_XDECREF(data);
  if (!ok) return 0;
  /* _check_row: the compiled test of a row that passes, else the reference (it raises) */
  PyObject* last = NULL;
  if (b[L_CHECKED] != Py_None) {
    PyObject* last_row = PyObject_GetAttr(loop, s_last_row);
    PyObject* k_row = last_row == NULL ? NULL : PyLong_FromSsize_t(k_now);
    if (k_row != NULL) {
      PyObject* const ca[6] = {row, b[L_CHECK_INDEX], b[L_HUGE], last_row, b[L_TURN_LIMIT],
                               k_row};
      last = PyObject_Vectorcall(b[L_CHECKED], ca, 6, NULL);
    }
    Py_XDECREF(k_row);
    Py_XDECREF(last_row);
    if (last == NULL) {
      Py_DECREF(row);
      return 0;
    }
  }
  int passed = 0;
  if (last != NULL && last != Py_None) {
    passed = PyObject_IsTrue(last);
    if (passed > 0) passed = PyObject_SetAttr(loop, s_last_row, last) == 0 ? 1 : -1;
  }
  Py_XDECREF(last);
  if (passed < 0) {
    Py_DECREF(row);
    return 0;
  }
  if (!passed) {
    PyObject* r = PyObject_CallMethodOneArg(loop, s_check_row, row);
    if (r == NULL) {
      Py_DECREF(row);
      return 0;
    }
    Py_DECREF(r);
  }
  Py_DECREF(row);
  hooks = PyObject_GetAttr(loop, s_after_tick);
  ok = hooks != NULL && run_hooks(hooks, loop, k);
  Py_XDECREF(hooks);
  return ok;
}

static PyObject* loop_tick(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 2) {
    PyErr_Format(PyExc_TypeError, "_tick.loop_tick: expected 2 arguments, got %zd", nargs);
    return NULL;
  }
  PyObject *loop = args[0], *bound = args[1];
  if (!PyTuple_CheckExact(bound) || PyTuple_GET_SIZE(bound) != L_N) {
    PyErr_SetString(PyExc_TypeError, "_tick.loop_tick: expected the loop's tick tuple");
    return NULL;
  }
  PyObject* const* b = &PyTuple_GET_ITEM(bound, 0);
  PyObject* timer = PyObject_GetAttr(loop, s_timer);
  if (timer == NULL) return NULL;
  Py_DECREF(timer);
  if (timer != Py_None) Py_RETURN_FALSE; /* the reference's parts, timed */
  /* if self.error is not None or self.trace.rows >= len(self.trace.data): return */
  PyObject* error = PyObject_GetAttr(loop, s_error);
  if (error == NULL) return NULL;
  Py_DECREF(error);
  if (error != Py_None) Py_RETURN_TRUE;
  PyObject* trace = PyObject_GetAttr(loop, s_trace);
  PyObject* k = trace == NULL ? NULL : PyObject_GetAttr(trace, s_rows);
  PyObject* data = k == NULL ? NULL : PyObject_GetAttr(trace, s_data);
  const Py_ssize_t n = data == NULL ? -1 : PyObject_Length(data);
  Py_XDECREF(data);
  PyObject* limit = n < 0 ? NULL : PyLong_FromSsize_t(n);
  const int full = limit == NULL ? -1 : PyObject_RichCompareBool(k, limit, Py_GE);
  Py_XDECREF(limit);
  if (full != 0) {
    Py_XDECREF(k);
    Py_XDECREF(trace);
    if (full < 0) return NULL;
    Py_RETURN_TRUE;
  }
  /* try: ... except BaseException as error: self.error = error */
  const Py_ssize_t k_now = PyLong_AsSsize_t(k);
  const int ok = !(k_now == -1 && PyErr_Occurred()) &&
                 loop_tick_body(self, loop, b, trace, k, k_now);
  Py_DECREF(k);
  Py_DECREF(trace);
  if (!ok) {
    PyObject *type, *value, *tb;
    PyErr_Fetch(&type, &value, &tb);
    PyErr_NormalizeException(&type, &value, &tb);
    if (tb != NULL && value != NULL) PyException_SetTraceback(value, tb);
    const int kept = value != NULL && PyObject_SetAttr(loop, s_error, value) == 0;
    Py_XDECREF(type);
    Py_XDECREF(value);
    Py_XDECREF(tb);
    if (!kept) return NULL;
  }
  Py_RETURN_TRUE;
}

static PyMethodDef methods[] = {
    {"bubbles", (PyCFunction)(void (*)(void))bubbles, METH_FASTCALL,
     "Occluders._bubbles: one plume's live bubbles' centres."},
    {"eq6", (PyCFunction)(void (*)(void))eq6, METH_FASTCALL,
     "end.eq6_rates for a servo that does not compensate."},
    {"eq6_compensated", (PyCFunction)(void (*)(void))eq6_compensated, METH_FASTCALL,
     "end.eq6_rates for a servo that compensates (Servo.compensated per axis)."},
    {"encoder", (PyCFunction)(void (*)(void))encoder, METH_FASTCALL,
     "End.encoder_rad: the gimbal's angles in whole encoder counts."},
    {"send", (PyCFunction)(void (*)(void))send, METH_FASTCALL,
     "gimbal.send: the rates after the backlash and the scan angles into ctrl."},
    {"attitude", (PyCFunction)(void (*)(void))attitude, METH_FASTCALL,
     "trace.write_attitude's columns from a quaternion and body rates."},
    {"plan", (PyCFunction)(void (*)(void))plan, METH_FASTCALL,
     "The servo command stage's tick (servo_command.c)."},
    {"first", (PyCFunction)(void (*)(void))first, METH_FASTCALL,
     "servo_command.send_first: plan on ctrl's rates, its first Goal Velocities into ctrl."},
    {"put", (PyCFunction)(void (*)(void))put, METH_FASTCALL,
     "row[index[i]] = float(values[i]) for each i."},
    {"sway", (PyCFunction)(void (*)(void))sway, METH_FASTCALL,
     "SwayDrift.apply on the default hull (IdealPilot)."},
    {"path", (PyCFunction)(void (*)(void))path, METH_FASTCALL,
     "PathDrift.apply on the default hull (IdealPilot)."},
    {"steer", (PyCFunction)(void (*)(void))steer, METH_FASTCALL,
     "End._steer after the supervisor: send, first and the row's pointing columns."},
    {"end_tick", (PyCFunction)(void (*)(void))end_tick, METH_FASTCALL,
     "End.tick whole on its steady path (sim/end.py)"},
    {"loop_tick", (PyCFunction)(void (*)(void))loop_tick, METH_FASTCALL,
     "ClosedLoop._tick whole (sim/loop.py)"},
    {"steer_whole", (PyCFunction)(void (*)(void))steer_whole, METH_FASTCALL,
     "End._steer whole: eq6, the Reading, the supervisor's period, then steer."},
    {"row_checked", (PyCFunction)(void (*)(void))row_checked, METH_FASTCALL,
     "ClosedLoop._check_row's test of a row that passes it."},
    {"waterline", (PyCFunction)(void (*)(void))waterline, METH_FASTCALL,
     "Waterline.tick's steady period: every hull's fraction as held."},
    {"waves", (PyCFunction)(void (*)(void))waves, METH_FASTCALL,
     "WavesDrift.apply on the default hull (IdealPilot)."},
    {"thrust", (PyCFunction)(void (*)(void))thrust, METH_FASTCALL,
     "ThrusterPilot's period: track, hold_attitude and finish's allocation."},
    {"vehicle", (PyCFunction)(void (*)(void))vehicle, METH_FASTCALL,
     "A thruster vehicle's whole period: the drift's or the station's, the pilot's, the water."},
    {"hold", (PyCFunction)(void (*)(void))uwoc_hold, METH_FASTCALL,
     "hold(array, writable): the array's float64 buffer acquired once (py_buffer.h)."},
    {"rows", (PyCFunction)(void (*)(void))rows, METH_FASTCALL,
     "rows(trace): a row cursor on a trace held for the run (a held row buffer)."},
    {"seek", (PyCFunction)(void (*)(void))seek, METH_FASTCALL,
     "seek(cursor, k): the cursor onto row k."},
    {"take", (PyCFunction)(void (*)(void))take, METH_FASTCALL,
     "take(row, index): row's values at index as a list of floats."},
    {"stepper_bind", (PyCFunction)(void (*)(void))uwoc_stepper_bind, METH_FASTCALL,
     "stepper_bind(...): a handle on one world's stepping (stepper.c)."},
    {"step_period", (PyCFunction)(void (*)(void))uwoc_step_period, METH_FASTCALL,
     "step_period(handle, tick, loop): a control period's physics and tick (stepper.c)."},
    {"step_across", (PyCFunction)(void (*)(void))uwoc_step_across, METH_FASTCALL,
     "step_across(handle, tick, loop): a period's rest, then the next tick's step "
     "(stepper.c)."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_tick",
                                    "The closed loop's per-tick helpers (tick_module.c).", -1,
                                    methods};

PyMODINIT_FUNC PyInit__tick(void) {
  if (!steer_names() || !loop_names()) return NULL;
  PyObject* m = PyModule_Create(&module);
  if (m == NULL) return NULL;
  if (PyModule_AddIntConstant(m, "layout", uwoc_servo_layout()) < 0 ||
      PyModule_AddIntConstant(m, "n_params", uwoc_servo_n_params()) < 0 ||
      PyModule_AddIntConstant(m, "mujoco_version", uwoc_stepper_mujoco_version()) < 0 ||
      PyModule_AddIntConstant(m, "version", UWOC_TICK_VERSION) < 0) {
    Py_DECREF(m);
    return NULL;
  }
  return m;
}
