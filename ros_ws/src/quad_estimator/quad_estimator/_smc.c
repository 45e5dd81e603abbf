/*
 * One exchange period of the thesis's estimators (4.7) and (4.10) in C: the arithmetic of
 * quad_estimator.smc.LeaderEstimator._step_thesis_python, operation for operation, in IEEE
 * double precision (built with -ffp-contract=off: no fused multiply-add). The Python
 * method stays the reference; test_smc.py requires this module to give the same estimate to
 * the bit. Built by colcon with the package (setup.py); when it is missing, smc.py uses the
 * Python version.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>

static double sgn(double x)
{
  return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0);
}

/*
 * step(nb, p0, p1, p2, v0, v1, v2, psi, psi1, h, substeps, a1, b1h, a2, b2h) -> 8-tuple
 * nb: flat sequence, per neighbour: w, p (3), v (3), a (3), psi, psi_d1, psi_d2 (13 floats).
 */
static PyObject *step(PyObject *self, PyObject *args)
{
  PyObject *seq;
  double p[3], v[3], psi, psi1, h, a1, b1h, a2, b2h;
  int substeps;
  if (!PyArg_ParseTuple(args, "Odddddddddidddd", &seq, &p[0], &p[1], &p[2], &v[0], &v[1],
                        &v[2], &psi, &psi1, &h, &substeps, &a1, &b1h, &a2, &b2h)) {
    return NULL;
  }
  PyObject *fast = PySequence_Fast(seq, "nb must be a sequence of floats");
  if (fast == NULL) {
    return NULL;
  }
  Py_ssize_t len = PySequence_Fast_GET_SIZE(fast);
  if (len % 13 != 0) {
    Py_DECREF(fast);
    PyErr_SetString(PyExc_ValueError, "nb must hold 13 floats per neighbour");
    return NULL;
  }
  Py_ssize_t count = len / 13;
  double *nb = PyMem_Malloc(sizeof(double) * (len > 0 ? len : 1));
  if (nb == NULL) {
    Py_DECREF(fast);
    return PyErr_NoMemory();
  }
  for (Py_ssize_t i = 0; i < len; ++i) {
    nb[i] = PyFloat_AsDouble(PySequence_Fast_GET_ITEM(fast, i));
  }
  Py_DECREF(fast);
  if (PyErr_Occurred()) {
    PyMem_Free(nb);
    return NULL;
  }
  for (int k = 0; k < substeps; ++k) {
    double tau = (double)k * h;
    double c = 0.5 * tau * tau;
    double sp[3] = {0.0, 0.0, 0.0}, sv[3] = {0.0, 0.0, 0.0}, sy = 0.0, sr = 0.0;
    for (Py_ssize_t n = 0; n < count; ++n) {
      const double *r = nb + 13 * n;
      double w = r[0];
      for (int i = 0; i < 3; ++i) {
        sp[i] += w * (p[i] - (r[1 + i] + tau * r[4 + i] + c * r[7 + i]));
        sv[i] += w * (v[i] - (r[4 + i] + tau * r[7 + i]));
      }
      sy += w * (psi - (r[10] + tau * r[11] + c * r[12]));
      sr += w * (psi1 - (r[11] + tau * r[12]));
    }
    for (int i = 0; i < 3; ++i) {
      p[i] = p[i] + h * (v[i] - a1 * sgn(sp[i]));
    }
    for (int i = 0; i < 3; ++i) {
      v[i] = v[i] - b1h * sgn(sv[i]);
    }
    psi = psi + h * (psi1 - a2 * sgn(sy));
    psi1 = psi1 - b2h * sgn(sr);
  }
  PyMem_Free(nb);
  return Py_BuildValue("(dddddddd)", p[0], p[1], p[2], v[0], v[1], v[2], psi, psi1);
}

static PyMethodDef methods[] = {
  {"step", step, METH_VARARGS, "One period of (4.7) and (4.10) (see quad_estimator.smc)."},
  {NULL, NULL, 0, NULL}
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_smc", NULL, -1, methods};

PyMODINIT_FUNC PyInit__smc(void)
{
  return PyModule_Create(&module);
}
