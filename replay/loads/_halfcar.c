/*
 * Compiled step loop of replay.loads: the nonlinear half-vehicle (gravity
 * times a load factor per half step, tyre lift-off, table-driven dampers,
 * longitudinal load transfer) integrated with classic RK4 at a fixed step.
 *
 * The fast twin of replay/loads/_reference.py, which is the readable
 * specification (parameter layout, inputs at half steps, outputs); the
 * tests check that both agree. Keep the two in step. Only the CPython C API
 * is used (no numpy headers): all arrays arrive as buffers.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>

#define NP 17

static double damper(double v, const double *vel, const double *force, Py_ssize_t n)
{
    Py_ssize_t j;
    if (v <= vel[0]) {
        j = 0;
    } else if (v >= vel[n - 1]) {
        j = n - 2;
    } else {
        Py_ssize_t lo = 0, hi = n - 1;
        while (hi - lo > 1) {
            Py_ssize_t mid = (lo + hi) / 2;
            if (vel[mid] <= v) lo = mid; else hi = mid;
        }
        j = lo;
    }
    double slope = (force[j + 1] - force[j]) / (vel[j + 1] - vel[j]);
    return force[j] + slope * (v - vel[j]);
}

typedef struct {
    const double *p;
    const double *dv[2];
    const double *df[2];
    Py_ssize_t dn[2];
} model_t;

static void forces(const model_t *m, const double *x, const double *u, double *o)
{
    const double *p = m->p;
    double a = p[4], b = p[5];
    double cf = x[2] - x[0] - a * x[1];
    double cr = x[3] - x[0] + b * x[1];
    double dcf = x[6] - x[4] - a * x[5];
    double dcr = x[7] - x[4] + b * x[5];
    double fsf = p[6] * (cf + p[13]) + damper(dcf, m->dv[0], m->df[0], m->dn[0]);
    double fsr = p[7] * (cr + p[14]) + damper(dcr, m->dv[1], m->df[1], m->dn[1]);
    double def_f = u[0] - x[2] + p[15];
    double def_r = u[2] - x[3] + p[16];
    double ftf = def_f > 0 ? p[8] * def_f + p[10] * (u[1] - x[6]) : 0.0;
    double ftr = def_r > 0 ? p[9] * def_r + p[10] * (u[3] - x[7]) : 0.0;
    o[0] = ftf > 0.0 ? ftf : 0.0;
    o[1] = ftr > 0.0 ? ftr : 0.0;
    o[2] = fsf;
    o[3] = fsr;
    o[4] = cf + p[13];
    o[5] = cr + p[14];
}

static void deriv(const model_t *m, const double *x, const double *u, double ax, double nz,
                  double *d)
{
    const double *p = m->p;
    double o[6];
    forces(m, x, u, o);
    double ms = p[0], js = p[1], mf = p[2], mr = p[3], a = p[4], b = p[5], g = p[11] * nz;
    d[0] = x[4]; d[1] = x[5]; d[2] = x[6]; d[3] = x[7];
    d[4] = (o[2] + o[3]) / ms - g;
    d[5] = (a * o[2] - b * o[3] + ms * ax * p[12]) / js;
    d[6] = (o[0] - o[2]) / mf - g;
    d[7] = (o[1] - o[3]) / mr - g;
}

/* run(p, u, ax, nz, dvf, dff, dvr, dfr, state, h, out) -> None */
static PyObject *run(PyObject *self, PyObject *args)
{
    Py_buffer pb, ub, axb, nzb, b0, b1, b2, b3, sb, ob;
    double h;
    if (!PyArg_ParseTuple(args, "y*y*y*y*y*y*y*y*w*dw*", &pb, &ub, &axb, &nzb, &b0, &b1, &b2,
                          &b3, &sb, &h, &ob))
        return NULL;
    PyObject *result = NULL;
    Py_ssize_t n_out = ob.len / (Py_ssize_t)(6 * sizeof(double));
    Py_ssize_t n_half = ub.len / (Py_ssize_t)(4 * sizeof(double));
    if (pb.len != NP * (Py_ssize_t)sizeof(double) || sb.len != 8 * (Py_ssize_t)sizeof(double)
        || n_out < 1 || n_half < 2 * n_out - 1
        || axb.len / (Py_ssize_t)sizeof(double) < 2 * n_out - 1
        || nzb.len / (Py_ssize_t)sizeof(double) < 2 * n_out - 1
        || b0.len != b1.len || b2.len != b3.len || b0.len < 2 * (Py_ssize_t)sizeof(double)
        || b2.len < 2 * (Py_ssize_t)sizeof(double)) {
        PyErr_SetString(PyExc_ValueError, "_halfcar.run: inconsistent buffer sizes");
        goto done;
    }
    model_t m;
    m.p = (const double *)pb.buf;
    m.dv[0] = (const double *)b0.buf; m.df[0] = (const double *)b1.buf;
    m.dv[1] = (const double *)b2.buf; m.df[1] = (const double *)b3.buf;
    m.dn[0] = b0.len / (Py_ssize_t)sizeof(double);
    m.dn[1] = b2.len / (Py_ssize_t)sizeof(double);
    const double *u = (const double *)ub.buf;
    const double *ax = (const double *)axb.buf;
    const double *nz = (const double *)nzb.buf;
    double *x = (double *)sb.buf;
    double *out = (double *)ob.buf;
    double k1[8], k2[8], k3[8], k4[8], xt[8];
    Py_ssize_t n = n_out - 1;
    int bad = 0;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t k = 0; k <= n; k++) {
        forces(&m, x, u + 8 * k, out + 6 * k);
        if (k == n) break;
        const double *u0 = u + 8 * k, *u1 = u + 8 * k + 4, *u2 = u + 8 * k + 8;
        deriv(&m, x, u0, ax[2 * k], nz[2 * k], k1);
        for (int i = 0; i < 8; i++) xt[i] = x[i] + 0.5 * h * k1[i];
        deriv(&m, xt, u1, ax[2 * k + 1], nz[2 * k + 1], k2);
        for (int i = 0; i < 8; i++) xt[i] = x[i] + 0.5 * h * k2[i];
        deriv(&m, xt, u1, ax[2 * k + 1], nz[2 * k + 1], k3);
        for (int i = 0; i < 8; i++) xt[i] = x[i] + h * k3[i];
        deriv(&m, xt, u2, ax[2 * k + 2], nz[2 * k + 2], k4);
        for (int i = 0; i < 8; i++) {
            x[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            if (!isfinite(x[i])) bad = 1;
        }
        if (bad) { bad = (int)(k + 1); break; }
    }
    Py_END_ALLOW_THREADS
    if (bad) {
        PyErr_Format(PyExc_FloatingPointError, "the simulation diverged at step %d", bad - 1);
        goto done;
    }
    Py_INCREF(Py_None);
    result = Py_None;
done:
    PyBuffer_Release(&pb); PyBuffer_Release(&ub); PyBuffer_Release(&axb);
    PyBuffer_Release(&nzb);
    PyBuffer_Release(&b0); PyBuffer_Release(&b1); PyBuffer_Release(&b2); PyBuffer_Release(&b3);
    PyBuffer_Release(&sb); PyBuffer_Release(&ob);
    return result;
}

static PyMethodDef methods[] = {
    {"run", run, METH_VARARGS, "Integrate the half-vehicle (see _reference.run)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_halfcar", NULL, -1, methods};

PyMODINIT_FUNC PyInit__halfcar(void) { return PyModule_Create(&module); }
