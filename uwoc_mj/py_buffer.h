/* The compiled pieces' one reading of an array argument (include after Python.h and
   string.h). */
#ifndef UWOC_PY_BUFFER_H
#define UWOC_PY_BUFFER_H

/* A held buffer: a capsule of this name owns the Py_buffer of a C-contiguous float64 array,
   acquired once by uwoc_hold (a run binds MjData's arrays at its start), so that a call that
   reads or writes the array through uwoc_float64 acquires nothing (numpy's buffer protocol
   builds the format string at every acquisition). The export keeps the array alive for as long
   as the capsule lives; numpy's reference check refuses `a.resize(n)` meanwhile, but numpy
   does not count buffer exports, so `a.resize(n, refcheck=False)` would go through and leave
   the held pointer dangling: no held array is ever resized, and none is handed to a user. */
#define UWOC_HELD "uwoc_mj.held"

static inline void uwoc_held_free(PyObject* capsule) {
  Py_buffer* held = (Py_buffer*)PyCapsule_GetPointer(capsule, UWOC_HELD);
  if (held == NULL) return;
  PyBuffer_Release(held);
  PyMem_Free(held);
}

/* obj's buffer into view as C-contiguous float64 (writable when asked): 1; 0 with the buffer
   protocol's error set; -1 when it is not float64 (view released, no error set: the caller
   says what it expected). A held buffer (UWOC_HELD) is copied into view with no owner
   (view->obj NULL: PyBuffer_Release does nothing on it). */
static int uwoc_float64(PyObject* obj, Py_buffer* view, int writable) {
  if (PyCapsule_CheckExact(obj)) {
    const Py_buffer* held = (const Py_buffer*)PyCapsule_GetPointer(obj, UWOC_HELD);
    if (held == NULL) return 0;
    if (writable && held->readonly) {
      PyErr_SetString(PyExc_BufferError, "a held buffer that is read-only");
      return 0;
    }
    *view = *held;
    view->obj = NULL;
    return 1;
  }
  if (PyObject_GetBuffer(obj, view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT |
                                        (writable ? PyBUF_WRITABLE : 0)) < 0)
    return 0;
  const char* f = view->format;
  if (f != NULL && (f[0] == '<' || f[0] == '=' || f[0] == '@')) f++;
  if (view->itemsize != (Py_ssize_t)sizeof(double) || f == NULL || strcmp(f, "d") != 0) {
    PyBuffer_Release(view);
    return -1;
  }
  return 1;
}

/* hold(array, writable): array's C-contiguous float64 buffer acquired once, as a capsule
   (UWOC_HELD) that uwoc_float64 reads in place of the array (held for reading unless
   writable: a call that writes refuses it); a ValueError when array is not float64. A module exposes it as a METH_FASTCALL function. */
static inline PyObject* uwoc_hold(PyObject* self, PyObject* const* args, Py_ssize_t nargs) {
  (void)self;
  if (nargs != 2) {
    PyErr_Format(PyExc_TypeError, "hold: expected 2 arguments, got %zd", nargs);
    return NULL;
  }
  const int writable = PyObject_IsTrue(args[1]);
  if (writable < 0) return NULL;
  if (PyCapsule_CheckExact(args[0])) {
    PyErr_SetString(PyExc_TypeError, "hold: expected an array, got a held buffer");
    return NULL;
  }
  Py_buffer* held = (Py_buffer*)PyMem_Malloc(sizeof(Py_buffer));
  if (held == NULL) return PyErr_NoMemory();
  const int got = uwoc_float64(args[0], held, writable);
  if (got <= 0) {
    PyMem_Free(held);
    if (got < 0) PyErr_SetString(PyExc_ValueError, "hold: expected a float64 array");
    return NULL;
  }
  if (!writable) held->readonly = 1; /* held for reading: a writer refuses it */
  PyObject* capsule = PyCapsule_New(held, UWOC_HELD, uwoc_held_free);
  if (capsule == NULL) {
    PyBuffer_Release(held);
    PyMem_Free(held);
  }
  return capsule;
}

#endif
