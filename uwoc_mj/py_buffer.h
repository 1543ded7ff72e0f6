/* The compiled pieces' one reading of an array argument (include after Python.h and
   string.h). */
#ifndef UWOC_PY_BUFFER_H
#define UWOC_PY_BUFFER_H

/* obj's buffer into view as C-contiguous float64 (writable when asked): 1; 0 with the buffer
   protocol's error set; -1 when it is not float64 (view released, no error set: the caller
   says what it expected). */
static int uwoc_float64(PyObject* obj, Py_buffer* view, int writable) {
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

#endif
