/* One-pass kernels of onboard.classified_log (optional: each has a pure-Python twin).
 *
 * onboard.classified_log._columns walks 3,600 record objects six times in Python
 * to check and extract them; extract() does the same in one pass. text_shape()
 * and key_count() let every JSON document be checked for depth before it is
 * parsed and for duplicate keys after (orjson and json keep the last of a key
 * given twice, silently). Their specification is the pure-Python code in
 * classified_log.py, used when this module is not built; tests check that both
 * give the same verdicts and values.
 *
 * extract(records, t_s, distance_m, speed_mps, curvature_1pm, accel_lon_mps2, class_index)
 *   records: a list; the six outputs are writable buffers of len(records)
 *   float64 (the first five) and int64 (class_index).
 *   Returns a dict {reason: seconds} of the unclassified seconds when every
 *   record is an object with numbers (int or float, not bool) for t_s and
 *   distance_m, a number or null for speed_mps and curvature_1pm (which may
 *   be missing; NaN and infinite numbers are refused), a class "A".."H" or
 *   null, and a reason that is null exactly when there is a class (a string
 *   otherwise); accel_lon_mps2 may be missing too, else a number or null like
 *   curvature_1pm; null (and a missing optional key) becomes NaN (-1 for the
 *   class); gd_n0_m3 and class_margin_dec may be there too (checked in
 *   Python); a record with any other key is refused. Returns None otherwise. Range checks (>= 0, increasing, the
 *   physical bounds) stay in Python, on the arrays.
 *
 * text_shape(buffer) -> (depth, keys)
 *   Of a JSON text: the deepest nesting of objects and arrays, and the number of
 *   ':' outside strings, which is the number of object keys (a key given twice
 *   counts twice). One pass over the bytes, without the GIL; meaningful for
 *   valid JSON (orjson decides validity afterwards).
 *
 * key_count(obj) -> int
 *   The number of keys of every dict in a parsed JSON value (dicts and lists
 *   nested at most 1,000 deep: deeper raises RecursionError; the callers check
 *   the text's depth first).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>

static PyObject *k_t, *k_dist, *k_speed, *k_class, *k_reason, *k_curv, *k_gd, *k_margin,
    *k_accel;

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
    PyObject *recs, *o[6];
    if (!PyArg_ParseTuple(args, "O!OOOOOO", &PyList_Type, &recs, &o[0], &o[1], &o[2], &o[3],
                          &o[4], &o[5]))
        return NULL;
    Py_ssize_t n = PyList_GET_SIZE(recs);
    Py_buffer v[6];
    int got = 0;
    for (; got < 6; got++)
        if (writable(o[got], &v[got], n, got == 5 ? (Py_ssize_t)sizeof(int64_t)
                                                  : (Py_ssize_t)sizeof(double)) < 0)
            goto fail;
    double *t = v[0].buf, *d = v[1].buf, *s = v[2].buf, *c = v[3].buf, *a = v[4].buf;
    int64_t *k = v[5].buf;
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
        PyObject *xa = PyDict_GetItemWithError(r, k_accel); /* optional */
        if (xa == NULL && PyErr_Occurred()) break;
        /* the certainty keys are optional too (checked in Python where a log has them) */
        int gd = PyDict_Contains(r, k_gd), margin = PyDict_Contains(r, k_margin);
        if (gd < 0 || margin < 0) break;
        if (PyDict_GET_SIZE(r) != 5 + (xc != NULL) + (xa != NULL) + gd + margin) {
            /* a key of no record */
            ok = 0;
            break;
        }
        if (number(xt, &t[i]) != 1 || number(xd, &d[i]) != 1 ||
            !number_or_null(xs, &s[i]) || !number_or_null(xc, &c[i]) ||
            !number_or_null(xa, &a[i])) {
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
    for (int j = 0; j < 6; j++) PyBuffer_Release(&v[j]);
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

static PyObject *text_shape(PyObject *self, PyObject *arg) {
    Py_buffer b;
    if (PyObject_GetBuffer(arg, &b, PyBUF_SIMPLE) < 0) return NULL;
    const unsigned char *p = b.buf;
    Py_ssize_t n = b.len, depth = 0, deepest = 0, keys = 0;
    Py_BEGIN_ALLOW_THREADS
    int in_string = 0;
    for (Py_ssize_t i = 0; i < n; i++) {
        unsigned char c = p[i];
        if (in_string) {
            if (c == '\\')
                i++; /* the escaped character, whatever it is */
            else if (c == '"')
                in_string = 0;
        } else if (c == '"') {
            in_string = 1;
        } else if (c == '{' || c == '[') {
            if (++depth > deepest) deepest = depth;
        } else if (c == '}' || c == ']') {
            depth--;
        } else if (c == ':') {
            keys++;
        }
    }
    Py_END_ALLOW_THREADS
    PyBuffer_Release(&b);
    return Py_BuildValue("nn", deepest, keys);
}

/* The keys of x and of everything in it; -1 with an error set. */
static Py_ssize_t keys_in(PyObject *x, int depth) {
    if (depth > 1000) {
        PyErr_SetString(PyExc_RecursionError, "key_count: nested more than 1,000 deep");
        return -1;
    }
    Py_ssize_t total = 0;
    if (PyDict_Check(x)) {
        Py_ssize_t pos = 0;
        PyObject *k, *v;
        total = PyDict_GET_SIZE(x);
        while (PyDict_Next(x, &pos, &k, &v)) {
            if (PyDict_Check(v) || PyList_Check(v)) {
                Py_ssize_t m = keys_in(v, depth + 1);
                if (m < 0) return -1;
                total += m;
            }
        }
    } else if (PyList_Check(x)) {
        for (Py_ssize_t i = 0; i < PyList_GET_SIZE(x); i++) {
            PyObject *v = PyList_GET_ITEM(x, i);
            if (PyDict_Check(v) || PyList_Check(v)) {
                Py_ssize_t m = keys_in(v, depth + 1);
                if (m < 0) return -1;
                total += m;
            }
        }
    }
    return total;
}

static PyObject *key_count(PyObject *self, PyObject *arg) {
    Py_ssize_t n = keys_in(arg, 0);
    return n < 0 ? NULL : PyLong_FromSsize_t(n);
}

static PyMethodDef methods[] = {
    {"extract", extract, METH_VARARGS, "The per-second records as columns (see the source)."},
    {"text_shape", text_shape, METH_O, "Depth and key count of a JSON text (see the source)."},
    {"key_count", key_count, METH_O, "Keys of every dict in a parsed JSON value."},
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
    k_gd = PyUnicode_InternFromString("gd_n0_m3");
    k_margin = PyUnicode_InternFromString("class_margin_dec");
    k_accel = PyUnicode_InternFromString("accel_lon_mps2");
    if (!k_t || !k_dist || !k_speed || !k_class || !k_reason || !k_curv || !k_gd || !k_margin
        || !k_accel)
        return NULL;
    return PyModule_Create(&module);
}
