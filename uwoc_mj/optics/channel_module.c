/*
  The Python module uwoc_mj.optics._channel: channel.c's geometry, built by the package's own
  build (setup.py, `pip install .` or `python setup.py build_ext --inplace`).
  uwoc_mj/optics/channel.py is the Python side (Channel.geometry, with its Python reference).

  geometry(site_xpos, site_xmat, xmat, ray, led, photodiode, boresight, base): MjData's
  arrays (float64, C order), the ray's direction (3, written) and the rows' ids; returns
  (distance, cos theta, cos off-axis, pan, tilt, x, y of the line in the photodiode's
  frame), or None for a zero distance (the reference says what happens then).

  quadrants(...): the physical chain's four quadrant samples (optics/chains.py,
  PhysicalChain.read_quadrants), CPython's round (halves to even) written out.
*/
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <string.h>
#include "../py_buffer.h"

int uwoc_channel_layout(void);
int uwoc_channel_geometry(const double* lp, const double* pp, const double* lm,
                          const double* pm, const double* bm, const double* rm, double* ray,
                          double* out, double* bl);
void uwoc_channel_angles(const double* bl, double hypot_b, double hypot_l, double* out);
int uwoc_chain_quadrants(const double* p, double* out);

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
  PyObject* args[2] = {PyFloat_FromDouble(x), PyFloat_FromDouble(y)};
  PyObject* r = NULL;
  if (args[0] != NULL && args[1] != NULL) r = PyObject_Vectorcall(py_hypot, args, 2, NULL);
  Py_XDECREF(args[0]);
  Py_XDECREF(args[1]);
  if (r == NULL) return 0;
  *out = PyFloat_AsDouble(r);
  Py_DECREF(r);
  return !(*out == -1.0 && PyErr_Occurred());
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

static PyMethodDef methods[] = {
    {"quadrants", (PyCFunction)(void (*)(void))quadrants, METH_FASTCALL,
     "chains.PhysicalChain.read_quadrants' samples (channel.c)."},
    {"geometry", (PyCFunction)(void (*)(void))geometry, METH_FASTCALL,
     "Channel.geometry's arithmetic (channel.c)."},
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_channel",
                                    "The channel's geometry (channel.c).", -1, methods};

PyMODINIT_FUNC PyInit__channel(void) {
  PyObject* math = PyImport_ImportModule("math");
  if (math == NULL) return NULL;
  py_hypot = PyObject_GetAttrString(math, "hypot");
  Py_DECREF(math);
  if (py_hypot == NULL) return NULL;
  PyObject* m = PyModule_Create(&module);
  if (m == NULL) return NULL;
  if (PyModule_AddIntConstant(m, "layout", uwoc_channel_layout()) < 0) {
    Py_DECREF(m);
    return NULL;
  }
  return m;
}
