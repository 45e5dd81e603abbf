/*
 * One RK4 step of the quadrotor model in C: the arithmetic of quad_sim.dynamics.rk4_step and
 * _derivative_floats, operation for operation, in IEEE double precision (built with
 * -ffp-contract=off, no fused multiply-add, so every product and sum is rounded as
 * Python rounds it). The Python functions stay the reference; test_dynamics.py requires this
 * module to give the same state to the bit. Built by colcon with the package (setup.py); when
 * it is missing, dynamics.py uses the Python version.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>

static void derivative(const double *x, double f, double t0, double t1, double t2, double m,
                       const double *j, const double *e, double g, double *out)
{
  double qw = x[6], qx = x[7], qy = x[8], qz = x[9];
  double w1 = x[10], w2 = x[11], w3 = x[12];
  double a = f / m;
  double b3x = 2.0 * (qx * qz + qw * qy);
  double b3y = 2.0 * (qy * qz - qw * qx);
  double b3z = 1.0 - 2.0 * (qx * qx + qy * qy);
  double h1 = j[0] * w1, h2 = j[1] * w2, h3 = j[2] * w3;
  out[0] = x[3];
  out[1] = x[4];
  out[2] = x[5];
  out[3] = a * b3x + e[0];
  out[4] = a * b3y + e[1];
  out[5] = a * b3z - g + e[2];
  out[6] = 0.5 * (-qx * w1 - qy * w2 - qz * w3);
  out[7] = 0.5 * (qw * w1 + qy * w3 - qz * w2);
  out[8] = 0.5 * (qw * w2 - qx * w3 + qz * w1);
  out[9] = 0.5 * (qw * w3 + qx * w2 - qy * w1);
  out[10] = (t0 + e[3] - (w2 * h3 - w3 * h2)) / j[0];
  out[11] = (t1 + e[4] - (w3 * h1 - w1 * h3)) / j[1];
  out[12] = (t2 + e[5] - (w1 * h2 - w2 * h1)) / j[2];
}

/* One RK4 step in place (quad_sim.dynamics.rk4_step_python) */
static void step(double *x, double dt, double f, double t0, double t1, double t2, double m,
                 const double *j, const double *e, double g)
{
  double y[13], k1[13], k2[13], k3[13], k4[13];
  double h = 0.5 * dt;
  derivative(x, f, t0, t1, t2, m, j, e, g, k1);
  for (int i = 0; i < 13; ++i) y[i] = x[i] + h * k1[i];
  derivative(y, f, t0, t1, t2, m, j, e, g, k2);
  for (int i = 0; i < 13; ++i) y[i] = x[i] + h * k2[i];
  derivative(y, f, t0, t1, t2, m, j, e, g, k3);
  for (int i = 0; i < 13; ++i) y[i] = x[i] + dt * k3[i];
  derivative(y, f, t0, t1, t2, m, j, e, g, k4);
  double c = dt / 6.0;
  for (int i = 0; i < 13; ++i) {
    y[i] = x[i] + c * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
  }
  /* Python: xn[6] ** 2 + ...: a float power of 2 is the product, correctly rounded */
  double n = sqrt(y[6] * y[6] + y[7] * y[7] + y[8] * y[8] + y[9] * y[9]);
  for (int i = 6; i < 10; ++i) y[i] /= n;
  for (int i = 0; i < 13; ++i) x[i] = y[i];
}

/* rk4(x: 13 floats, dt, thrust, t0, t1, t2, mass, j0, j1, j2, e0..e5, gravity[, steps=1])
 * -> list: ``steps`` RK4 steps with the inputs held */
static PyObject *rk4(PyObject *self, PyObject *args)
{
  PyObject *seq;
  double dt, f, t0, t1, t2, m, j[3], e[6], g;
  int steps = 1;
  if (!PyArg_ParseTuple(args, "Odddddddddddddddd|i", &seq, &dt, &f, &t0, &t1, &t2, &m, &j[0],
                        &j[1], &j[2], &e[0], &e[1], &e[2], &e[3], &e[4], &e[5], &g, &steps)) {
    return NULL;
  }
  PyObject *fast = PySequence_Fast(seq, "x must be a sequence of 13 floats");
  if (fast == NULL) {
    return NULL;
  }
  if (PySequence_Fast_GET_SIZE(fast) != 13) {
    Py_DECREF(fast);
    PyErr_SetString(PyExc_ValueError, "x must have 13 elements");
    return NULL;
  }
  double x[13];
  for (int i = 0; i < 13; ++i) {
    x[i] = PyFloat_AsDouble(PySequence_Fast_GET_ITEM(fast, i));
  }
  Py_DECREF(fast);
  if (PyErr_Occurred()) {
    return NULL;
  }
  for (int s = 0; s < steps; ++s) {
    step(x, dt, f, t0, t1, t2, m, j, e, g);
  }
  PyObject *out = PyList_New(13);
  if (out == NULL) {
    return NULL;
  }
  for (int i = 0; i < 13; ++i) {
    PyList_SET_ITEM(out, i, PyFloat_FromDouble(x[i]));
  }
  return out;
}

static PyMethodDef methods[] = {
  {"rk4", rk4, METH_VARARGS, "One RK4 step of the quadrotor model (see quad_sim.dynamics)."},
  {NULL, NULL, 0, NULL}
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_rk4", NULL, -1, methods};

PyMODINIT_FUNC PyInit__rk4(void)
{
  return PyModule_Create(&module);
}
