/* The per-second records of a classified log as columns, in one pass (optional kernel).
 *
 * onboard.classified_log._columns walks 3,600 record objects six times in Python
 * to check and extract them; this does the same in one pass. Its specification
 * is the pure-Python path in classified_log.py, used when this module is not
 * built; tests check that both accept and reject the same documents and give
 * the same columns.
 *
 * extract(records, t_s, distance_m, speed_mps, curvature_1pm, class_index)
 *   records: a list; the five outputs are writable buffers of len(records)
 *   float64 (the first four) and int64 (class_index).
 *   Returns a dict {reason: seconds} of the unclassified seconds when every
 *   record is an object with numbers (int or float, not bool) for t_s and
 *   distance_m, a number or null for speed_mps and curvature_1pm (which may
 *   be missing; NaN and infinite numbers are refused), a class "A".."H" or
 *   null, and a reason that is null exactly when there is a class (a string
 *   otherwise); null becomes NaN (-1 for the class). Returns None otherwise.
 *   Range checks (>= 0, increasing, ...) stay in Python, on the arrays.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>

static PyObject *k_t, *k_dist, *k_speed, *k_class, *k_reason, *k_curv;

/* 1: a number stored in *out; 0: not a number; -1 with an error set. */
static int number(PyObject *x, double *out) {
    if (PyFloat_CheckExact(x)) {
        *out = PyFloat_AS_DOUBLE(x);
        return 1;
    }
    if (PyLong_CheckExact(x)) { /* bool is a subclass, not exact */
        double v = PyLong_AsDouble(x);
        if (v == -1.0 && PyErr_Occurred()) {
            PyErr_Clear(); /* too large for a double: not a valid number here */
            return 0;
        }
        *out = v;
        return 1;
    }
    return 0;
}

/* 1: ok (NaN for null); 0: invalid. */
static int number_or_null(PyObject *x, double *out) {
    if (x == NULL || x == Py_None) {
        *out = NAN;
        return 1;
    }
    if (!number(x, out)) return 0;
    return isfinite(*out) ? 1 : 0;
}

static int writable(PyObject *obj, Py_buffer *view, Py_ssize_t n, Py_ssize_t itemsize) {
    if (PyObject_GetBuffer(obj, view, PyBUF_WRITABLE | PyBUF_C_CONTIGUOUS) < 0) return -1;
    if (view->len != n * itemsize) {
        PyBuffer_Release(view);
        PyErr_SetString(PyExc_ValueError, "output buffer of the wrong size");
        return -1;
    }
    return 0;
}

static PyObject *extract(PyObject *self, PyObject *args) {
    PyObject *recs, *o[5];
    if (!PyArg_ParseTuple(args, "O!OOOOO", &PyList_Type, &recs, &o[0], &o[1], &o[2], &o[3],
                          &o[4]))
        return NULL;
    Py_ssize_t n = PyList_GET_SIZE(recs);
    Py_buffer v[5];
    int got = 0;
    for (; got < 5; got++)
        if (writable(o[got], &v[got], n, got == 4 ? (Py_ssize_t)sizeof(int64_t)
                                                  : (Py_ssize_t)sizeof(double)) < 0)
            goto fail;
    double *t = v[0].buf, *d = v[1].buf, *s = v[2].buf, *c = v[3].buf;
    int64_t *k = v[4].buf;
    PyObject *counts = PyDict_New();
    if (counts == NULL) goto fail;
    int ok = 1;
    for (Py_ssize_t i = 0; i < n && ok; i++) {
        PyObject *r = PyList_GET_ITEM(recs, i);
        if (!PyDict_Check(r)) { ok = 0; break; }
        PyObject *xt = PyDict_GetItemWithError(r, k_t);
        PyObject *xd = xt ? PyDict_GetItemWithError(r, k_dist) : NULL;
        PyObject *xs = xd ? PyDict_GetItemWithError(r, k_speed) : NULL;
        PyObject *xk = xs ? PyDict_GetItemWithError(r, k_class) : NULL;
        PyObject *xw = xk ? PyDict_GetItemWithError(r, k_reason) : NULL;
        if (xw == NULL) { /* a key is missing (or an error: reported below) */
            ok = 0;
            break;
        }
        PyObject *xc = PyDict_GetItemWithError(r, k_curv); /* optional */
        if (xc == NULL && PyErr_Occurred()) break;
        if (number(xt, &t[i]) != 1 || number(xd, &d[i]) != 1 ||
            !number_or_null(xs, &s[i]) || !number_or_null(xc, &c[i])) {
            ok = 0;
            break;
        }
        if (xk == Py_None) {
            k[i] = -1;
            if (!PyUnicode_CheckExact(xw)) { ok = 0; break; }
            PyObject *prev = PyDict_GetItemWithError(counts, xw);
            if (prev == NULL && PyErr_Occurred()) break;
            long m = prev ? PyLong_AsLong(prev) + 1 : 1;
            PyObject *count = PyLong_FromLong(m);
            if (count == NULL || PyDict_SetItem(counts, xw, count) < 0) {
                Py_XDECREF(count);
                break;
            }
            Py_DECREF(count);
        } else {
            if (xw != Py_None || !PyUnicode_CheckExact(xk) || PyUnicode_GET_LENGTH(xk) != 1) {
                ok = 0;
                break;
            }
            Py_UCS4 letter = PyUnicode_READ_CHAR(xk, 0);
            if (letter < 'A' || letter > 'H') { ok = 0; break; }
            k[i] = (int64_t)(letter - 'A');
        }
    }
    for (int j = 0; j < 5; j++) PyBuffer_Release(&v[j]);
    if (PyErr_Occurred()) {
        Py_DECREF(counts);
        return NULL;
    }
    if (!ok) {
        Py_DECREF(counts);
        Py_RETURN_NONE;
    }
    return counts;
fail:
    for (int j = 0; j < got; j++) PyBuffer_Release(&v[j]);
    return NULL;
}

static PyMethodDef methods[] = {
    {"extract", extract, METH_VARARGS, "The per-second records as columns (see the source)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_records", NULL, -1, methods};

PyMODINIT_FUNC PyInit__records(void) {
    k_t = PyUnicode_InternFromString("t_s");
    k_dist = PyUnicode_InternFromString("distance_m");
    k_speed = PyUnicode_InternFromString("speed_mps");
    k_class = PyUnicode_InternFromString("class");
    k_reason = PyUnicode_InternFromString("reason");
    k_curv = PyUnicode_InternFromString("curvature_1pm");
    if (!k_t || !k_dist || !k_speed || !k_class || !k_reason || !k_curv) return NULL;
    return PyModule_Create(&module);
}
