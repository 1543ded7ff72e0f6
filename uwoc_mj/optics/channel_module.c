/*
  The Python module uwoc_mj.optics._channel: channel.c's geometry, built by the package's own
  build (setup.py, `pip install .` or `python setup.py build_ext --inplace`).
  uwoc_mj/optics/channel.py is the Python side (Channel.geometry, with its Python reference).

  geometry(site_xpos, site_xmat, xmat, ray, led, photodiode, boresight, base): MjData's
  arrays (float64, C order), the ray's direction (3, written) and the rows' ids; returns
  (distance, cos theta, cos off-axis, pan, tilt, x, y of the line in the photodiode's
  frame), or None for a zero distance (the reference says what happens then).

  aperture_rays(pos, mat, photodiode, led, ray, dist, ring, starts, dirs, lengths, scale):
  the seven aperture rays of Channel._aperture_clear (site_xpos, site_xmat, the sites' ids,
  the central ray's direction and length, the ring's 6 x 2 points; starts and dirs 7 x 3 and
  lengths 7 written; the ring's rays end at the LED plus scale times their offset, the
  source's aperture); returns the lengths as a tuple of floats.

  aperture_unblocked(starts, dirs, lengths, clear, centres, radii, pos, photodiode, ray,
  dist, ring_radius): how many of the rays in the bit mask clear no bubble blocks.

  quadrants(...): the physical chain's four quadrant samples (optics/chains.py,
  PhysicalChain.read_quadrants), CPython's round (halves to even) written out.

  noise_variances(chain, a, b): the physical chain's noise_variance at a and at b, its
  attributes read now (optics/chains.py, PhysicalChain.noise_variance), or None where the
  method would divide by zero. paper_noise_variances(chain, a, b): the same for the paper
  chain with the detector's noise (PaperChain.noise_variance), or None.

  sight_bind(model, data, model_address, data_address, mj_ray_address, site_xpos,
  site_xmat, xmat, ray, led, photodiode, boresight, base, groups, exclude_body, lens_geom,
  cast): a handle on one channel's geometry and central ray in one world: the MjData
  arrays' buffers held, the mjModel and mjData pointers (model._address, data._address)
  and MuJoCo's own mj_ray (its address in libmujoco) kept, with references to the objects
  they belong to. sight(handle): geometry's numbers and, when cast, MuJoCo's mj_ray along
  the central ray (groups: mj_ray's geom groups, 6 bytes; flg_static 1; exclude_body
  excluded) as 1.0 when no geom but the LED's lens (lens_geom) is hit before the LED, else
  0.0 (None for cast 0), as Channel._seen computes it through the binding: (distance,
  cos theta, cos off-axis, pan, tilt, x, y, clear of geoms), or None for a zero distance.
  rays_clear(handle, starts, dirs, lengths): the bit mask (bit i: ray i) of the seven
  aperture rays (7 x 3 starts and unit directions, 7 lengths) that mj_ray finds clear of
  geoms but the LED's lens short of their length, as Channel._aperture_clear's loop does.
  measure_bind(measurement, constants[, chain, chndtr]): a handle on one channel's
  measurement (channel.py's Channel._bind_measure, UWOC_MEASURE_CONSTANTS floats;
  measurement: the Measurement class, a tuple subclass; chain: the physical chain whose gain
  state the measurement reads and writes as its Python does, or None; chndtr: scipy's, a
  capsule of scipy.special.cython_special's __pyx_capi__, for a Gaussian beam, or None).
  measure(handle, distance, cos theta, cos off-axis, pan, tilt, fraction, clear, fading,
  unit noise[, shares, quadrant noise]): Channel.measure's arithmetic after the geometry
  (channel.c's uwoc_channel_measure: the paper's LED or a Gaussian beam, the paper's chain
  or the physical chain on one detector or a quadrant detector's four, the last two
  arguments its four shares and unit noises, read only for it) as a Measurement, or None
  where Python would raise or takes the Gaussian tail (the reference then runs).
  chndtr_usable(capsule): whether the capsule is scipy's chndtr for doubles.
  link_columns(handle, power, los, in_view, saturated): sim/end.py's
  link_values(*link_state(...)) for a link without pointing jitter (channel.c's
  uwoc_link_columns), a handle from measure_bind(None, UWOC_LINK_CONSTANTS floats:
  Link._columns_bound), or None where Python would raise.
  mujoco_version: mjVERSION_HEADER of the headers compiled against (mj_ray's signature;
  channel_native.py uses sight only with that MuJoCo).
*/
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>
#include <mujoco/mujoco.h>
#include "../py_buffer.h"
#include "../py_math.h"

int uwoc_channel_layout(void);
int uwoc_channel_geometry(const double* lp, const double* pp, const double* lm,
                          const double* pm, const double* bm, const double* rm, double* ray,
                          double* out, double* bl);
void uwoc_channel_angles(const double* bl, double hypot_b, double hypot_l, double* out);
int uwoc_chain_quadrants(const double* p, double* out);
double uwoc_chain_noise_variance(const double* p, double signal_v);
double uwoc_paper_noise_variance(const double* p, double signal_v);
typedef double (*uwoc_chndtr_fn)(double, double, double, int);
int uwoc_channel_measure(const double* c, const double* in, const double* quad,
                         uwoc_chndtr_fn chndtr, double* g, double* out);
int uwoc_link_columns(const double* c, double power, int los, int in_view, int saturated,
                      double* out);
void uwoc_aperture_rays(const double* pp, const double* pm, const double* lp,
                        const double* ray, double dist, const double* ring, double* starts,
                        double* dirs, double* lengths, double scale);
int uwoc_aperture_unblocked(const double* starts, const double* dirs, const double* lengths,
                            int clear, const double* centres, const double* radii,
                            Py_ssize_t n, const double* pp, const double* ray, double dist,
                            double ring_radius);

static PyObject* py_hypot = NULL;  /* math.hypot: CPython's own, not the C library's */

/* A C-contiguous float64 buffer; its length in doubles into n. */
static int doubles(PyObject* obj, Py_buffer* view, int writable, Py_ssize_t* n) {
  const int got = uwoc_float64(obj, view, writable);
  if (got == 0) return 0;
  if (got < 0) {
    PyErr_SetString(PyExc_ValueError, "_channel.geometry: expected float64 arrays");
    return 0;
  }
  *n = view->len / (Py_ssize_t)sizeof(double);
  return 1;
}

static int call_hypot(double x, double y, double* out) {
  return py_call_hypot(py_hypot, x, y, out);
}

static PyObject* geometry(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 8) {
    PyErr_Format(PyExc_TypeError, "_channel.geometry: expected 8 arguments, got %zd", nargs);
    return NULL;
  }
  Py_ssize_t id[4];
  for (int i = 0; i < 4; i++) {
    id[i] = PyLong_AsSsize_t(args[4 + i]);
    if (id[i] == -1 && PyErr_Occurred()) return NULL;
  }
  Py_buffer v[4];
  Py_ssize_t n[4];
  int got = 0;
  for (; got < 4; got++)
    if (!doubles(args[got], &v[got], got == 3, &n[got])) break;
  PyObject* result = NULL;
  if (got == 4) {
    const double *xpos = v[0].buf, *smat = v[1].buf, *bmat = v[2].buf;
    const Py_ssize_t led = id[0], pd = id[1], bs = id[2], base = id[3];
    if (n[3] < 3 || led < 0 || pd < 0 || bs < 0 || base < 0 || 3 * led + 3 > n[0] ||
        3 * pd + 3 > n[0] || 9 * led + 9 > n[1] || 9 * pd + 9 > n[1] ||
        9 * bs + 9 > n[1] || 9 * base + 9 > n[2]) {
      PyErr_SetString(PyExc_IndexError, "_channel.geometry: an id outside MjData's arrays");
    } else {
      double out[7], bl[6];
      if (uwoc_channel_geometry(xpos + 3 * led, xpos + 3 * pd, smat + 9 * led, smat + 9 * pd,
                                smat + 9 * bs, bmat + 9 * base, (double*)v[3].buf, out, bl)) {
        result = Py_NewRef(Py_None);
      } else {
        double hb, hl;
        if (call_hypot(bl[0], bl[1], &hb) && call_hypot(bl[3], bl[4], &hl)) {
          uwoc_channel_angles(bl, hb, hl, out);
          result = Py_BuildValue("(ddddddd)", out[0], out[1], out[2], out[3], out[4],
                                 out[5], out[6]);
        }
      }
    }
  }
  for (int i = 0; i < got; i++) PyBuffer_Release(&v[i]);
  return result;
}

/* quadrants(x1, s0, s1, s2, s3, gain, n0, n1, n2, n3, volts_per_watt, amps_per_watt, z, z2,
   i_var_const, i_var_slope, lsb, full_scale, scale): channel.c's uwoc_chain_quadrants ->
   (sum, qpd_pan, qpd_tilt, saturated) or None (the reference says what happens then). */
static PyObject* quadrants(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 19) {
    PyErr_Format(PyExc_TypeError, "_channel.quadrants: expected 19 floats, got %zd", nargs);
    return NULL;
  }
  double p[19], out[4];
  for (int i = 0; i < 19; i++) {
    p[i] = PyFloat_Check(args[i]) ? PyFloat_AS_DOUBLE(args[i]) : PyFloat_AsDouble(args[i]);
    if (p[i] == -1.0 && PyErr_Occurred()) return NULL;
  }
  if (uwoc_chain_quadrants(p, out)) Py_RETURN_NONE;
  return Py_BuildValue("(dddO)", out[0], out[1], out[2], out[3] ? Py_True : Py_False);
}

/* The physical chain's attributes its noise variance reads, in uwoc_chain_noise_variance's
   order, and the paper chain's with the detector's noise, in uwoc_paper_noise_variance's;
   interned at the module's init. */
static const char* NOISE_NAMES[7] = {"volts_per_watt", "channels", "_z2", "_i_var_const",
                                     "_i_var_slope", "_quantisation_v2", "_scale"};
static PyObject* noise_names[7];
static const char* PAPER_NOISE_NAMES[7] = {"volts_per_watt", "_shot_a2_per_w_hz",
                                           "_bandwidth_hz", "_background_a2", "_dark_a2",
                                           "_thermal_a2", "_volts_per_amp"};
static PyObject* paper_noise_names[7];
static PyObject* detector_noise_name;

typedef double (*noise_variance_fn)(const double*, double);

/* (f(p, a), f(p, b)) with p the chain's seven attributes names, read now as the method reads
   them; None where the method would divide by zero (p[0], or p[1] where check_second), for
   the caller to ask the method. */
static PyObject* two_variances(const char* name, PyObject* const* args, Py_ssize_t nargs,
                               PyObject* const* names, noise_variance_fn f,
                               int check_second) {
  if (nargs != 3) {
    PyErr_Format(PyExc_TypeError, "_channel.%s: expected 3 arguments, got %zd", name, nargs);
    return NULL;
  }
  double p[7], signal[2];
  for (int i = 0; i < 7; i++) {
    PyObject* v = PyObject_GetAttr(args[0], names[i]);
    if (v == NULL) return NULL;
    p[i] = PyFloat_Check(v) ? PyFloat_AS_DOUBLE(v) : PyFloat_AsDouble(v);
    Py_DECREF(v);
    if (p[i] == -1.0 && PyErr_Occurred()) return NULL;
  }
  for (int i = 0; i < 2; i++) {
    signal[i] = PyFloat_Check(args[1 + i]) ? PyFloat_AS_DOUBLE(args[1 + i])
                                           : PyFloat_AsDouble(args[1 + i]);
    if (signal[i] == -1.0 && PyErr_Occurred()) return NULL;
  }
  if (p[0] == 0.0 || (check_second && p[1] == 0.0)) Py_RETURN_NONE;
  return Py_BuildValue("(dd)", f(p, signal[0]), f(p, signal[1]));
}

/* noise_variances(chain, a, b): (chain.noise_variance(a), chain.noise_variance(b)) for a
   chains.PhysicalChain as its class defines it (the caller checks), the chain's attributes
   read as the method reads them, now (its gain moves them); None where Python would raise
   (no volts per watt or no channels: a division by zero), for the caller to ask the
   method. */
static PyObject* noise_variances(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  return two_variances("noise_variances", args, nargs, noise_names,
                       uwoc_chain_noise_variance, 1);
}

/* paper_noise_variances(chain, a, b): the same for a chains.PaperChain as its class
   defines it (the caller checks) with the detector's noise; None where the method would
   not take that path (detector_noise false: its constant R_sys) or would divide by zero
   (no volts per watt), for the caller to ask the method. */
static PyObject* paper_noise_variances(PyObject* self, PyObject* const* args,
                                       Py_ssize_t nargs) {
  if (nargs == 3) {
    PyObject* flag = PyObject_GetAttr(args[0], detector_noise_name);
    if (flag == NULL) return NULL;
    const int on = PyObject_IsTrue(flag);
    Py_DECREF(flag);
    if (on < 0) return NULL;
    if (!on) Py_RETURN_NONE;
  }
  return two_variances("paper_noise_variances", args, nargs, paper_noise_names,
                       uwoc_paper_noise_variance, 0);
}

/* Buffers args[first..first+count) as float64 (writable where the mask's bit is set), each
   at least its minimum length in doubles; 1, or 0 with an error set (views released). */
static int float64_views(const char* name, PyObject* const* args, int count, int writable,
                         const Py_ssize_t* least, Py_buffer* views, Py_ssize_t* n) {
  for (int i = 0; i < count; i++) {
    const int got = uwoc_float64(args[i], &views[i], (writable >> i) & 1);
    if (got == 1) {
      n[i] = views[i].len / (Py_ssize_t)sizeof(double);
      if (n[i] >= least[i]) continue;
      PyBuffer_Release(&views[i]);
      PyErr_Format(PyExc_ValueError, "_channel.%s: argument %d holds %zd doubles, "
                   "expected at least %zd", name, i, n[i], least[i]);
    } else if (got < 0) {
      PyErr_Format(PyExc_ValueError, "_channel.%s: expected float64 arrays", name);
    }
    for (int j = 0; j < i; j++) PyBuffer_Release(&views[j]);
    return 0;
  }
  return 1;
}

static int site_id(PyObject* arg, Py_ssize_t n_pos, Py_ssize_t* id) {
  *id = PyLong_AsSsize_t(arg);
  if (*id == -1 && PyErr_Occurred()) return 0;
  if (*id < 0 || 3 * *id + 3 > n_pos) {
    PyErr_SetString(PyExc_IndexError, "_channel: a site id outside MjData's arrays");
    return 0;
  }
  return 1;
}

static PyObject* aperture_rays(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 11) {
    PyErr_Format(PyExc_TypeError, "_channel.aperture_rays: expected 11 arguments, got %zd",
                 nargs);
    return NULL;
  }
  const double dist = PyFloat_AsDouble(args[5]), scale = PyFloat_AsDouble(args[10]);
  if (PyErr_Occurred()) return NULL;
  /* site_xpos, site_xmat, ray, ring, starts, dirs, lengths */
  PyObject* const arrays[7] = {args[0], args[1], args[4], args[6], args[7], args[8], args[9]};
  const Py_ssize_t least[7] = {3, 9, 3, 12, 21, 21, 7};
  Py_buffer v[7];
  Py_ssize_t n[7];
  if (!float64_views("aperture_rays", arrays, 7, 0x70, least, v, n)) return NULL;
  PyObject* result = NULL;
  Py_ssize_t pd, led;
  if (site_id(args[2], n[0], &pd) && site_id(args[3], n[0], &led)) {
    if (9 * pd + 9 > n[1]) {
      PyErr_SetString(PyExc_IndexError, "_channel: a site id outside MjData's arrays");
    } else {
      const double *pos = v[0].buf, *mat = v[1].buf;
      double* lengths = v[6].buf;
      uwoc_aperture_rays(pos + 3 * pd, mat + 9 * pd, pos + 3 * led, v[2].buf, dist, v[3].buf,
                         v[4].buf, v[5].buf, lengths, scale);
      result = Py_BuildValue("(ddddddd)", lengths[0], lengths[1], lengths[2], lengths[3],
                             lengths[4], lengths[5], lengths[6]);
    }
  }
  for (int i = 0; i < 7; i++) PyBuffer_Release(&v[i]);
  return result;
}

static PyObject* aperture_unblocked(PyObject* self, PyObject* const* args,
                                    Py_ssize_t nargs) {
  if (nargs != 11) {
    PyErr_Format(PyExc_TypeError,
                 "_channel.aperture_unblocked: expected 11 arguments, got %zd", nargs);
    return NULL;
  }
  const long clear = PyLong_AsLong(args[3]);
  if (clear == -1 && PyErr_Occurred()) return NULL;
  const double dist = PyFloat_AsDouble(args[9]), ring = PyFloat_AsDouble(args[10]);
  if (PyErr_Occurred()) return NULL;
  /* starts, dirs, lengths, centres, radii, site_xpos, ray */
  PyObject* const arrays[7] = {args[0], args[1], args[2], args[4], args[5], args[6], args[8]};
  const Py_ssize_t least[7] = {21, 21, 7, 0, 0, 3, 3};
  Py_buffer v[7];
  Py_ssize_t n[7];
  if (!float64_views("aperture_unblocked", arrays, 7, 0, least, v, n)) return NULL;
  PyObject* result = NULL;
  Py_ssize_t pd;
  if (n[3] != 3 * n[4]) {
    PyErr_SetString(PyExc_ValueError,
                    "_channel.aperture_unblocked: expected centres (n, 3) and radii (n,)");
  } else if (site_id(args[7], n[5], &pd)) {
    const double* pos = v[5].buf;
    result = PyLong_FromLong(uwoc_aperture_unblocked(
        v[0].buf, v[1].buf, v[2].buf, (int)(clear & 0x7f), v[3].buf, v[4].buf, n[4],
        pos + 3 * pd, v[6].buf, dist, ring));
  }
  for (int i = 0; i < 7; i++) PyBuffer_Release(&v[i]);
  return result;
}

/* MuJoCo's mj_ray, called through its address (the headers give its signature). */
typedef mjtNum (*mj_ray_fn)(const mjModel*, const mjData*, const mjtNum*, const mjtNum*,
                            const mjtByte*, mjtBool, int, int*, mjtNum*);

#define SIGHT_CAPSULE "uwoc_mj.optics._channel.sight"

/* sight_bind's handle: the buffers (site_xpos, site_xmat, xmat, ray) held for its life. */
typedef struct {
  PyObject* keep;  /* (model, data): the objects the pointers below belong to */
  Py_buffer view[4];
  const double *lp, *pp, *lm, *pm, *bm, *rm;
  double* ray;
  const mjModel* m;
  const mjData* d;
  mj_ray_fn cast;
  mjtByte groups[mjNGROUP];
  int exclude, lens, casts;
} Sight;

static void sight_free(PyObject* capsule) {
  Sight* s = PyCapsule_GetPointer(capsule, SIGHT_CAPSULE);
  if (s == NULL) return;
  for (int i = 0; i < 4; i++) PyBuffer_Release(&s->view[i]);
  Py_XDECREF(s->keep);
  PyMem_Free(s);
}

static PyObject* sight_bind(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 17) {
    PyErr_Format(PyExc_TypeError, "_channel.sight_bind: expected 17 arguments, got %zd",
                 nargs);
    return NULL;
  }
  void* address[3];
  for (int i = 0; i < 3; i++) {
    address[i] = PyLong_AsVoidPtr(args[2 + i]);
    if (address[i] == NULL) {
      if (!PyErr_Occurred())
        PyErr_SetString(PyExc_ValueError, "_channel.sight_bind: a null address");
      return NULL;
    }
  }
  long id[7];  /* led, photodiode, boresight, base, (groups), exclude_body, lens, cast */
  for (int i = 0; i < 7; i++) {
    PyObject* arg = args[i < 4 ? 9 + i : 10 + i];
    id[i] = PyLong_AsLong(arg);
    if (id[i] == -1 && PyErr_Occurred()) return NULL;
  }
  Py_buffer groups;
  if (PyObject_GetBuffer(args[13], &groups, PyBUF_SIMPLE) < 0) return NULL;
  const int groups_ok = groups.len == mjNGROUP;
  Sight* s = PyMem_Calloc(1, sizeof(Sight));
  if (s == NULL || !groups_ok) {
    PyBuffer_Release(&groups);
    PyMem_Free(s);
    if (groups_ok) return PyErr_NoMemory();
    PyErr_Format(PyExc_ValueError, "_channel.sight_bind: expected %d geom groups", mjNGROUP);
    return NULL;
  }
  memcpy(s->groups, groups.buf, mjNGROUP);
  PyBuffer_Release(&groups);
  const Py_ssize_t least[4] = {3, 9, 9, 3};
  Py_ssize_t n[4];
  if (!float64_views("sight_bind", args + 5, 4, 0x8, least, s->view, n)) {
    PyMem_Free(s);
    return NULL;
  }
  const long led = id[0], pd = id[1], bs = id[2], base = id[3];
  if (led < 0 || pd < 0 || bs < 0 || base < 0 || 3 * led + 3 > n[0] || 3 * pd + 3 > n[0] ||
      9 * led + 9 > n[1] || 9 * pd + 9 > n[1] || 9 * bs + 9 > n[1] || 9 * base + 9 > n[2]) {
    for (int i = 0; i < 4; i++) PyBuffer_Release(&s->view[i]);
    PyMem_Free(s);
    PyErr_SetString(PyExc_IndexError, "_channel.sight_bind: an id outside MjData's arrays");
    return NULL;
  }
  const double *xpos = s->view[0].buf, *smat = s->view[1].buf, *bmat = s->view[2].buf;
  s->lp = xpos + 3 * led;
  s->pp = xpos + 3 * pd;
  s->lm = smat + 9 * led;
  s->pm = smat + 9 * pd;
  s->bm = smat + 9 * bs;
  s->rm = bmat + 9 * base;
  s->ray = s->view[3].buf;
  s->m = address[0];
  s->d = address[1];
  s->cast = (mj_ray_fn)address[2];
  s->exclude = (int)id[4];
  s->lens = (int)id[5];
  s->casts = id[6] != 0;
  s->keep = PyTuple_Pack(2, args[0], args[1]);
  PyObject* capsule = s->keep == NULL ? NULL : PyCapsule_New(s, SIGHT_CAPSULE, sight_free);
  if (capsule == NULL) {
    for (int i = 0; i < 4; i++) PyBuffer_Release(&s->view[i]);
    Py_XDECREF(s->keep);
    PyMem_Free(s);
  }
  return capsule;
}

static PyObject* sight(PyObject* self, PyObject* capsule) {
  Sight* s = PyCapsule_GetPointer(capsule, SIGHT_CAPSULE);
  if (s == NULL) return NULL;
  double out[7], bl[6], hb, hl;
  if (uwoc_channel_geometry(s->lp, s->pp, s->lm, s->pm, s->bm, s->rm, s->ray, out, bl))
    Py_RETURN_NONE;
  if (!call_hypot(bl[0], bl[1], &hb) || !call_hypot(bl[3], bl[4], &hl)) return NULL;
  uwoc_channel_angles(bl, hb, hl, out);
  PyObject* clear = Py_None;
  if (s->casts) {
    int geom = -1;
    const mjtNum hit = s->cast(s->m, s->d, s->pp, s->ray, s->groups, 1, s->exclude, &geom,
                               NULL);
    clear = PyFloat_FromDouble(hit < 0 || geom == s->lens || hit >= out[0] ? 1.0 : 0.0);
    if (clear == NULL) return NULL;
  } else {
    Py_INCREF(clear);
  }
  PyObject* result = PyTuple_New(8);
  if (result == NULL) {
    Py_DECREF(clear);
    return NULL;
  }
  for (int i = 0; i < 7; i++) {
    PyObject* v = PyFloat_FromDouble(out[i]);
    if (v == NULL) {
      Py_DECREF(clear);
      Py_DECREF(result);
      return NULL;
    }
    PyTuple_SET_ITEM(result, i, v);
  }
  PyTuple_SET_ITEM(result, 7, clear);
  return result;
}

static PyObject* rays_clear(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 4) {
    PyErr_Format(PyExc_TypeError, "_channel.rays_clear: expected 4 arguments, got %zd",
                 nargs);
    return NULL;
  }
  Sight* s = PyCapsule_GetPointer(args[0], SIGHT_CAPSULE);
  if (s == NULL) return NULL;
  const Py_ssize_t least[3] = {21, 21, 7};
  Py_buffer v[3];
  Py_ssize_t n[3];
  if (!float64_views("rays_clear", args + 1, 3, 0, least, v, n)) return NULL;
  const double *starts = v[0].buf, *dirs = v[1].buf, *lengths = v[2].buf;
  long clear = 0;
  for (int i = 0; i < 7; i++) {
    int geom = -1;
    const mjtNum hit = s->cast(s->m, s->d, starts + 3 * i, dirs + 3 * i, s->groups, 1,
                               s->exclude, &geom, NULL);
    if (hit < 0 || geom == s->lens || hit >= lengths[i]) clear |= 1L << i;
  }
  for (int i = 0; i < 3; i++) PyBuffer_Release(&v[i]);
  return PyLong_FromLong(clear);
}

#define UWOC_MEASURE_CONSTANTS 43
#define UWOC_LINK_CONSTANTS 12
#define MEASURE_CAPSULE "uwoc_mj.optics._channel.measure"
/* scipy.special.cython_special's chndtr for doubles, as its __pyx_capi__ names it */
#define CHNDTR_SIGNATURE "double (double, double, double, int __pyx_skip_dispatch)"

typedef struct {
  double c[UWOC_MEASURE_CONSTANTS]; /* channel.c's (UWOC_MEASURE_CONSTANTS); or the link's
                                       UWOC_LINK_CONSTANTS */
  Py_ssize_t n;                     /* how many */
  PyTypeObject* type;               /* Measurement (a reference held), or NULL: a link's */
  PyObject* chain;                  /* the physical chain whose gain state is read and
                                       written (a reference held), or NULL */
  uwoc_chndtr_fn chndtr;            /* scipy's chndtr for a Gaussian beam, or NULL */
  PyObject* scipy;                  /* the capsule it came from (a reference held) */
} Measure;

/* The physical chain's attributes the measurement reads (gain_v_a, _scale, _z2,
   _i_var_const, _hold_level_v) and, where the gain moves, writes (and _floor_v); then
   saturated. Interned at the module's init. */
static const char* GAIN_NAMES[7] = {"gain_v_a", "_scale", "_z2", "_i_var_const",
                                    "_hold_level_v", "_floor_v", "saturated"};
static PyObject* gain_names[7];

static void measure_free(PyObject* capsule) {
  Measure* s = PyCapsule_GetPointer(capsule, MEASURE_CAPSULE);
  if (s == NULL) return;
  Py_XDECREF(s->type);
  Py_XDECREF(s->chain);
  Py_XDECREF(s->scipy);
  PyMem_Free(s);
}

/* chndtr_usable(capsule): whether it is scipy's chndtr for doubles (CHNDTR_SIGNATURE). */
static PyObject* chndtr_usable(PyObject* self, PyObject* capsule) {
  return PyBool_FromLong(PyCapsule_IsValid(capsule, CHNDTR_SIGNATURE));
}

static PyObject* measure_bind(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  const int link = nargs == 2 && args[0] == Py_None;
  if (!(nargs == 2 || nargs == 4) ||
      !(link || (PyType_Check(args[0]) &&
                 PyType_IsSubtype((PyTypeObject*)args[0], &PyTuple_Type))) ||
      !PyTuple_Check(args[1]) ||
      PyTuple_GET_SIZE(args[1]) != (link ? UWOC_LINK_CONSTANTS : UWOC_MEASURE_CONSTANTS) ||
      (nargs == 4 && args[3] != Py_None && !PyCapsule_IsValid(args[3], CHNDTR_SIGNATURE))) {
    PyErr_Format(PyExc_TypeError, "_channel.measure_bind: expected a tuple subclass and %d "
                 "constants (and the physical chain or None, scipy's chndtr or None), or "
                 "None and %d", UWOC_MEASURE_CONSTANTS, UWOC_LINK_CONSTANTS);
    return NULL;
  }
  Measure* s = PyMem_Calloc(1, sizeof(Measure));
  if (s == NULL) return PyErr_NoMemory();
  s->n = PyTuple_GET_SIZE(args[1]);
  for (Py_ssize_t i = 0; i < s->n; i++) {
    s->c[i] = PyFloat_AsDouble(PyTuple_GET_ITEM(args[1], i));
    if (s->c[i] == -1.0 && PyErr_Occurred()) {
      PyMem_Free(s);
      return NULL;
    }
  }
  s->type = link ? NULL : (PyTypeObject*)Py_NewRef(args[0]);
  if (nargs == 4) {
    s->chain = args[2] == Py_None ? NULL : Py_NewRef(args[2]);
    if (args[3] != Py_None) {
      s->chndtr = (uwoc_chndtr_fn)PyCapsule_GetPointer(args[3], CHNDTR_SIGNATURE);
      s->scipy = Py_NewRef(args[3]);
    }
  }
  PyObject* capsule = PyCapsule_New(s, MEASURE_CAPSULE, measure_free);
  if (capsule == NULL) {
    Py_XDECREF(s->type);
    Py_XDECREF(s->chain);
    Py_XDECREF(s->scipy);
    PyMem_Free(s);
  }
  return capsule;
}

static int as_double(PyObject* v, double* x) {
  *x = PyFloat_CheckExact(v) ? PyFloat_AS_DOUBLE(v) : PyFloat_AsDouble(v);
  return !(*x == -1.0 && PyErr_Occurred());
}

/* Four floats of a sequence (a tuple, a list, an array) into x. */
static int four_doubles(PyObject* seq, double* x) {
  PyObject* fast = PySequence_Fast(seq, "_channel.measure: expected four quadrants");
  if (fast == NULL) return 0;
  int ok = PySequence_Fast_GET_SIZE(fast) == 4;
  if (!ok) PyErr_SetString(PyExc_ValueError, "_channel.measure: expected four quadrants");
  for (int i = 0; ok && i < 4; i++) ok = as_double(PySequence_Fast_GET_ITEM(fast, i), &x[i]);
  Py_DECREF(fast);
  return ok;
}

static PyObject* measure(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 10 && nargs != 12) {
    PyErr_Format(PyExc_TypeError, "_channel.measure: expected 10 or 12 arguments, got %zd",
                 nargs);
    return NULL;
  }
  Measure* s = PyCapsule_GetPointer(args[0], MEASURE_CAPSULE);
  if (s == NULL) return NULL;
  if (s->type == NULL) {
    PyErr_SetString(PyExc_TypeError, "_channel.measure: a link's handle");
    return NULL;
  }
  const int quadrant = s->c[26] == 2.0; /* the shares and noise read (else not looked at) */
  if (quadrant && nargs != 12) {
    PyErr_SetString(PyExc_TypeError, "_channel.measure: a quadrant detector's chain takes "
                    "the quadrants' shares and unit noises");
    return NULL;
  }
  double x[9]; /* distance, cos theta, cos off, pan, tilt, fraction, clear, fading, noise */
  for (int i = 0; i < 9; i++)
    if (!as_double(args[1 + i], &x[i])) return NULL;
  double quad[8] = {0.0}; /* the four shares, the four unit noises */
  if (quadrant && !(four_doubles(args[10], quad) && four_doubles(args[11], quad + 4)))
    return NULL;
  /* the physical chain's gain state (physical_settle's g) */
  double g[8] = {0.0};
  PyObject* gain_now = NULL; /* the chain's gain_v_a as it is read */
  if (s->chain != NULL) {
    for (int i = 0; i < 5; i++) {
      PyObject* v = PyObject_GetAttr(s->chain, gain_names[i]);
      if (v == NULL) {
        Py_XDECREF(gain_now);
        return NULL;
      }
      const int ok = as_double(v, &g[i]);
      if (i == 0 && ok) {
        gain_now = v;
      } else {
        Py_DECREF(v);
      }
      if (!ok) {
        Py_XDECREF(gain_now);
        return NULL;
      }
    }
  }
  const double in[7] = {x[0], x[1], x[2], x[5], x[6], x[7], x[8]};
  double out[10];
  if (uwoc_channel_measure(s->c, in, quad, s->chndtr, g, out)) {
    Py_XDECREF(gain_now);
    Py_RETURN_NONE;
  }
  if (s->chain != NULL) { /* the chain's state as its Python leaves it */
    if (g[6] != 0.0) {
      Py_XDECREF(gain_now);
      gain_now = NULL;
      for (int i = 0; i < 6; i++) {
        PyObject* v = PyFloat_FromDouble(g[i]);
        if (v == NULL || PyObject_SetAttr(s->chain, gain_names[i], v) < 0) {
          Py_XDECREF(v);
          return NULL;
        }
        if (i == 0) {
          gain_now = v;
        } else {
          Py_DECREF(v);
        }
      }
    }
    if (PyObject_SetAttr(s->chain, gain_names[6], g[7] != 0.0 ? Py_True : Py_False) < 0) {
      Py_DECREF(gain_now);
      return NULL;
    }
  }
  /* v_d, signal, x1, distance, theta, pan, tilt, off-axis, los, clear, power, loss,
     qpd_pan, qpd_tilt, saturated, gain_v_a, fading (Measurement's fields in order) */
  const double fields[17] = {out[0], out[1], out[2], x[0], out[3], x[3], x[4], out[4], 0.0,
                             x[6], out[5], out[6], out[8], out[9], 0.0, s->c[20], out[7]};
  PyObject* result = s->type->tp_alloc(s->type, 17);
  if (result == NULL) {
    Py_XDECREF(gain_now);
    return NULL;
  }
  /* the fields Python passes through as they came: the distance, pan, tilt and clear */
  PyObject* passed[17] = {NULL};
  passed[3] = args[1];
  passed[5] = args[4];
  passed[6] = args[5];
  passed[9] = args[7];
  for (int i = 0; i < 17; i++) {
    PyObject* item;
    if (i == 8) {
      item = PyBool_FromLong(x[6] > 0.0);
    } else if (i == 14) {
      item = PyBool_FromLong(g[7] != 0.0);
    } else if (i == 15 && gain_now != NULL) {
      item = gain_now; /* the reference handed over */
      gain_now = NULL;
    } else if (passed[i] != NULL) {
      item = Py_NewRef(passed[i]);
    } else {
      item = PyFloat_FromDouble(fields[i]);
    }
    if (item == NULL) {
      Py_XDECREF(gain_now);
      Py_DECREF(result);
      return NULL;
    }
    PyTuple_SET_ITEM(result, i, item);
  }
  return result;
}

static PyObject* link_columns(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  if (nargs != 5) {
    PyErr_Format(PyExc_TypeError, "_channel.link_columns: expected 5 arguments, got %zd",
                 nargs);
    return NULL;
  }
  Measure* s = PyCapsule_GetPointer(args[0], MEASURE_CAPSULE);
  if (s == NULL) return NULL;
  if (s->type != NULL) {
    PyErr_SetString(PyExc_TypeError, "_channel.link_columns: a measurement's handle");
    return NULL;
  }
  const double power = PyFloat_CheckExact(args[1]) ? PyFloat_AS_DOUBLE(args[1])
                                                   : PyFloat_AsDouble(args[1]);
  if (power == -1.0 && PyErr_Occurred()) return NULL;
  int flag[3];
  for (int i = 0; i < 3; i++) {
    flag[i] = PyObject_IsTrue(args[2 + i]);
    if (flag[i] < 0) return NULL;
  }
  double out[5];
  if (uwoc_link_columns(s->c, power, flag[0], flag[1], flag[2], out)) Py_RETURN_NONE;
  return Py_BuildValue("(ddddd)", out[0], out[1], out[2], out[3], out[4]);
}

static PyMethodDef methods[] = {
    {"link_columns", (PyCFunction)(void (*)(void))link_columns, METH_FASTCALL,
     "The data link's columns of a row, without pointing jitter (channel.c)."},
    {"chndtr_usable", (PyCFunction)chndtr_usable, METH_O,
     "Whether a capsule is scipy.special.cython_special's chndtr for doubles."},
    {"measure_bind", (PyCFunction)(void (*)(void))measure_bind, METH_FASTCALL,
     "A handle on one channel's measurement after the geometry (channel.c)."},
    {"measure", (PyCFunction)(void (*)(void))measure, METH_FASTCALL,
     "Channel.measure's arithmetic for the paper's chain on the paper's LED (channel.c)."},
    {"rays_clear", (PyCFunction)(void (*)(void))rays_clear, METH_FASTCALL,
     "The bit mask of the aperture's seven rays clear of geoms (MuJoCo's mj_ray)."},
    {"sight_bind", (PyCFunction)(void (*)(void))sight_bind, METH_FASTCALL,
     "A handle on one channel's geometry and central ray (channel.c, MuJoCo's mj_ray)."},
    {"sight", (PyCFunction)sight, METH_O,
     "The geometry and the central ray's verdict through a sight_bind handle."},
    {"aperture_rays", (PyCFunction)(void (*)(void))aperture_rays, METH_FASTCALL,
     "Channel._aperture_clear's seven rays (channel.c)."},
    {"aperture_unblocked", (PyCFunction)(void (*)(void))aperture_unblocked, METH_FASTCALL,
     "How many clear aperture rays no bubble blocks (channel.c)."},
    {"quadrants", (PyCFunction)(void (*)(void))quadrants, METH_FASTCALL,
     "chains.PhysicalChain.read_quadrants' samples (channel.c)."},
    {"noise_variances", (PyCFunction)(void (*)(void))noise_variances, METH_FASTCALL,
     "chains.PhysicalChain.noise_variance at two signals (channel.c)."},
    {"paper_noise_variances", (PyCFunction)(void (*)(void))paper_noise_variances,
     METH_FASTCALL, "chains.PaperChain.noise_variance at two signals (channel.c)."},
    {"geometry", (PyCFunction)(void (*)(void))geometry, METH_FASTCALL,
     "Channel.geometry's arithmetic (channel.c)."},
    {"hold", (PyCFunction)(void (*)(void))uwoc_hold, METH_FASTCALL,
     "hold(array, writable): the array's float64 buffer acquired once (py_buffer.h)."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_channel",
                                    "The channel's geometry and measurement (channel.c).", -1,
                                    methods};

PyMODINIT_FUNC PyInit__channel(void) {
  py_hypot = py_math_hypot();
  if (py_hypot == NULL) return NULL;
  for (int i = 0; i < 7; i++) {
    gain_names[i] = PyUnicode_InternFromString(GAIN_NAMES[i]);
    noise_names[i] = PyUnicode_InternFromString(NOISE_NAMES[i]);
    paper_noise_names[i] = PyUnicode_InternFromString(PAPER_NOISE_NAMES[i]);
    if (gain_names[i] == NULL || noise_names[i] == NULL || paper_noise_names[i] == NULL)
      return NULL;
  }
  detector_noise_name = PyUnicode_InternFromString("detector_noise");
  if (detector_noise_name == NULL) return NULL;
  PyObject* m = PyModule_Create(&module);
  if (m == NULL) return NULL;
  if (PyModule_AddIntConstant(m, "layout", uwoc_channel_layout()) < 0 ||
      PyModule_AddIntConstant(m, "mujoco_version", mjVERSION_HEADER) < 0) {
    Py_DECREF(m);
    return NULL;
  }
  return m;
}
