/*
 * The Chapter 2 control law in C: the arithmetic of quad_control.lqr.lqr_law_python and the
 * scalar jets of quad_core.jets, operation for operation, in IEEE double precision (built
 * with -ffp-contract=off, so every product and sum is rounded as Python rounds it; the libm
 * functions are the ones Python's math module calls). The Python function stays the
 * reference; test_lqr.py requires this module to give the same command to the bit. Built by
 * colcon with the package (setup.py); when it is missing, lqr.py uses the Python version.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>

typedef struct {
  double v, d1, d2;
} jet;

static jet jet_make(double v, double d1, double d2)
{
  jet r = {v, d1, d2};
  return r;
}

static jet jet_add(jet a, jet b)
{
  return jet_make(a.v + b.v, a.d1 + b.d1, a.d2 + b.d2);
}

static jet jet_neg(jet a)
{
  return jet_make(-a.v, -a.d1, -a.d2);
}

static jet jet_sub(jet a, jet b)
{
  return jet_add(a, jet_neg(b));
}

static jet jet_mul(jet a, jet o)
{
  return jet_make(a.v * o.v, a.d1 * o.v + a.v * o.d1,
                  a.d2 * o.v + 2.0 * a.d1 * o.d1 + a.v * o.d2);
}

static jet jet_div(jet a, jet o)
{
  double c0 = a.v / o.v;
  double c1 = (a.d1 - c0 * o.d1) / o.v;
  double c2 = (a.d2 - 2.0 * c1 * o.d1 - c0 * o.d2) / o.v;
  return jet_make(c0, c1, c2);
}

static jet jet_apply(jet a, double f0, double f1, double f2)
{
  return jet_make(f0, f1 * a.d1, f2 * a.d1 * a.d1 + f1 * a.d2);
}

static jet jet_sin(jet a)
{
  double s = sin(a.v), c = cos(a.v);
  return jet_apply(a, s, c, -s);
}

static jet jet_cos(jet a)
{
  double s = sin(a.v), c = cos(a.v);
  return jet_apply(a, c, -s, -c);
}

static jet jet_tan(jet a)
{
  double t = tan(a.v);
  double sec2 = 1.0 + t * t;
  return jet_apply(a, t, sec2, 2.0 * t * sec2);
}

static jet jet_sqrt(jet a)
{
  double r = sqrt(a.v);
  return jet_apply(a, r, 0.5 / r, -0.25 / (r * a.v));
}

/* Python's max(lo, x) and min(hi, x): the first argument unless the second is beyond it */
static double py_max(double a, double b)
{
  return b > a ? b : a;
}

static double py_min(double a, double b)
{
  return b < a ? b : a;
}

static jet jet_asin(jet a)
{
  double x = py_max(-1.0, py_min(1.0, a.v));
  double k = py_max(1.0 - x * x, 1e-12);
  return jet_apply(a, asin(x), 1.0 / sqrt(k), x / (k * sqrt(k)));
}

static jet jet_atan2(jet y, jet x)
{
  double den = x.v * x.v + y.v * y.v;
  double num = x.v * y.d1 - y.v * x.d1;
  double dnum = x.v * y.d2 - y.v * x.d2;
  double dden = 2.0 * (x.v * x.d1 + y.v * y.d1);
  return jet_make(atan2(y.v, x.v), num / den, (dnum * den - num * dden) / (den * den));
}

/* float %, as Python's float_rem and numpy's remainder (quad_core.rotations.wrap_angle) */
static double py_mod(double vx, double wx)
{
  double mod = fmod(vx, wx);
  if (mod) {
    if ((wx < 0) != (mod < 0)) {
      mod += wx;
    }
  } else {
    mod = copysign(0.0, wx);
  }
  return mod;
}

static void gain(const double *k, double a0, double a1, double a2, double b0, double b1,
                 double b2, double *out)
{
  for (int i = 0; i < 3; ++i) {
    const double *r = k + 6 * i;
    out[i] = -(r[0] * a0 + r[1] * a1 + r[2] * a2) - (r[3] * b0 + r[4] * b1 + r[5] * b2);
  }
}

static double norm3(double x0, double x1, double x2)
{
  return sqrt(x0 * x0 + x1 * x1 + x2 * x2);
}

static int read_floats(PyObject *seq, double *out, Py_ssize_t n, const char *what)
{
  PyObject *fast = PySequence_Fast(seq, what);
  if (fast == NULL) {
    return -1;
  }
  if (PySequence_Fast_GET_SIZE(fast) != n) {
    Py_DECREF(fast);
    PyErr_SetString(PyExc_ValueError, what);
    return -1;
  }
  for (Py_ssize_t i = 0; i < n; ++i) {
    out[i] = PyFloat_AsDouble(PySequence_Fast_GET_ITEM(fast, i));
  }
  Py_DECREF(fast);
  return PyErr_Occurred() ? -1 : 0;
}

/* law(s: 13 floats, r: 18 floats, k: 45 floats) -> tuple of 23 (see lqr_law_python) */
static PyObject *law(PyObject *self, PyObject *args)
{
  PyObject *so, *ro, *ko;
  double s[13], r[18], k[45];
  if (!PyArg_ParseTuple(args, "OOO", &so, &ro, &ko)) {
    return NULL;
  }
  if (read_floats(so, s, 13, "s must be a sequence of 13 floats") < 0 ||
      read_floats(ro, r, 18, "r must be a sequence of 18 floats") < 0 ||
      read_floats(ko, k, 45, "k must be a sequence of 45 floats") < 0) {
    return NULL;
  }
  double px = s[0], py = s[1], pz = s[2], vx = s[3], vy = s[4], vz = s[5];
  double qw = s[6], qx = s[7], qy = s[8], qz = s[9], w0 = s[10], w1 = s[11], w2 = s[12];
  double m = k[36], j0 = k[37], j1 = k[38], j2 = k[39], g = k[40], nu_max = k[41];
  double f_min = k[42], tan_tilt = k[43], f_max = k[44];
  double r00 = 1.0 - 2.0 * (qy * qy + qz * qz);
  double r01 = 2.0 * (qx * qy - qw * qz);
  double r02 = 2.0 * (qx * qz + qw * qy);
  double r10 = 2.0 * (qx * qy + qw * qz);
  double r11 = 1.0 - 2.0 * (qx * qx + qz * qz);
  double r12 = 2.0 * (qy * qz - qw * qx);
  double r20 = 2.0 * (qx * qz - qw * qy);
  double r21 = 2.0 * (qy * qz + qw * qx);
  double r22 = 1.0 - 2.0 * (qx * qx + qy * qy);
  double ep0 = px - r[0], ep1 = py - r[1], ep2 = pz - r[2];
  double ev0 = vx - r[3], ev1 = vy - r[4], ev2 = vz - r[5];
  double n[3], c;
  gain(k, ep0, ep1, ep2, ev0, ev1, ev2, n);
  long flags = 0;
  double nn = norm3(n[0], n[1], n[2]);
  if (nu_max > 0.0 && nn > nu_max) {
    c = nu_max / nn;
    n[0] = n[0] * c;
    n[1] = n[1] * c;
    n[2] = n[2] * c;
    flags |= 1;
  }
  double ax = m * (n[0] + r[6]), ay = m * (n[1] + r[7]), az = m * (n[2] + g + r[8]);
  if (az < f_min) {
    az = f_min;
    flags |= 2;
  }
  double h = sqrt(ax * ax + ay * ay);
  double hmax = az * tan_tilt;
  if (h > hmax) {
    c = hmax / h;
    ax = ax * c;
    ay = ay * c;
    flags |= 4;
  }
  nn = norm3(ax, ay, az);
  if (nn > f_max) {
    c = f_max / nn;
    ax = ax * c;
    ay = ay * c;
    az = az * c;
    flags |= 8;
  }
  double f = norm3(ax, ay, az);
  double d1[3] = {0.0, 0.0, 0.0}, d2[3] = {0.0, 0.0, 0.0};
  if (!flags) {
    double fm = f / m;
    double e10 = fm * r02 - r[6], e11 = fm * r12 - r[7], e12 = fm * r22 - g - r[8];
    gain(k, ev0, ev1, ev2, e10, e11, e12, d1);
    d1[0] = m * (d1[0] + r[9]);
    d1[1] = m * (d1[1] + r[10]);
    d1[2] = m * (d1[2] + r[11]);
    double f1 = (ax * d1[0] + ay * d1[1] + az * d1[2]) / f;
    double e20 = (f1 * r02 + f * (r00 * w1 - r01 * w0)) / m - r[9];
    double e21 = (f1 * r12 + f * (r10 * w1 - r11 * w0)) / m - r[10];
    double e22 = (f1 * r22 + f * (r20 * w1 - r21 * w0)) / m - r[11];
    gain(k, e10, e11, e12, e20, e21, e22, d2);
    d2[0] = m * (d2[0] + r[12]);
    d2[1] = m * (d2[1] + r[13]);
    d2[2] = m * (d2[2] + r[14]);
  }
  /* desired attitude (lqr._desired_attitude_jets) */
  jet a1 = jet_make(ax, d1[0], d2[0]), a2 = jet_make(ay, d1[1], d2[1]);
  jet a3 = jet_make(az, d1[2], d2[2]), dpsi = jet_make(r[15], r[16], r[17]);
  jet cp = jet_cos(dpsi), sp = jet_sin(dpsi);
  jet dtheta = jet_atan2(jet_add(jet_mul(a1, cp), jet_mul(a2, sp)), a3);
  jet norm = jet_sqrt(jet_add(jet_add(jet_mul(a1, a1), jet_mul(a2, a2)), jet_mul(a3, a3)));
  jet dphi = jet_asin(jet_div(jet_sub(jet_mul(a1, sp), jet_mul(a2, cp)), norm));
  /* measured attitude and Euler rates */
  double theta = -asin(py_max(-1.0, py_min(1.0, r20)));
  double phi = atan2(r21, r22);
  double psi = atan2(r10, r00);
  double sf = sin(phi), cf = cos(phi), st = sin(theta), ct = cos(theta), tt = tan(theta);
  double phi1 = w0 + (sf * tt) * w1 + (cf * tt) * w2;
  double theta1 = cf * w1 - sf * w2;
  double psi1 = (sf / ct) * w1 + (cf / ct) * w2;
  jet jf = jet_make(phi, phi1, 0.0), jt = jet_make(theta, theta1, 0.0);
  jet jsf = jet_sin(jf), jcf = jet_cos(jf), jtt = jet_tan(jt), jct = jet_cos(jt);
  double wd01 = jet_mul(jsf, jtt).d1, wd02 = jet_mul(jcf, jtt).d1;
  double wd11 = jcf.d1, wd12 = -jsf.d1;
  double wd21 = jet_div(jsf, jct).d1, wd22 = jet_div(jcf, jct).d1;
  double t0 = phi - dphi.v, t1 = theta - dtheta.v;
  double t2 = py_mod(psi - dpsi.v + M_PI, 2.0 * M_PI) - M_PI;
  double u[3];
  gain(k + 18, t0, t1, t2, phi1 - dphi.d1, theta1 - dtheta.d1, psi1 - dpsi.d1, u);
  double y0 = (u[0] - (wd01 * w1 + wd02 * w2)) + dphi.d2;
  double y1 = (u[1] - (wd11 * w1 + wd12 * w2)) + dtheta.d2;
  double y2 = (u[2] - (wd21 * w1 + wd22 * w2)) + dpsi.d2;
  double x0 = y0 - st * y2;
  double x1 = cf * y1 + (sf * ct) * y2;
  double x2 = (cf * ct) * y2 - sf * y1;
  double h0 = j0 * w0, h1 = j1 * w1, h2 = j2 * w2;
  double out[23] = {f, j0 * x0 + (w1 * h2 - w2 * h1), j1 * x1 + (w2 * h0 - w0 * h2),
                    j2 * x2 + (w0 * h1 - w1 * h0), 0.0, ep0, ep1, ep2, t0, t1, t2,
                    dphi.v, dtheta.v, dpsi.v, ax, ay, az, d1[0], d1[1], d1[2],
                    d2[0], d2[1], d2[2]};
  PyObject *res = PyTuple_New(23);
  if (res == NULL) {
    return NULL;
  }
  for (int i = 0; i < 23; ++i) {
    PyObject *item = i == 4 ? PyLong_FromLong(flags) : PyFloat_FromDouble(out[i]);
    if (item == NULL) {
      Py_DECREF(res);
      return NULL;
    }
    PyTuple_SET_ITEM(res, i, item);
  }
  return res;
}

static PyMethodDef methods[] = {
  {"law", law, METH_VARARGS, "The Chapter 2 control law (see quad_control.lqr)."},
  {NULL, NULL, 0, NULL}
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_lqr", NULL, -1, methods};

PyMODINIT_FUNC PyInit__lqr(void)
{
  return PyModule_Create(&module);
}
