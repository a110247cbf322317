/* boomkit's compiled kernels: what every one of them shares (included by boomkit/_*.c).
 *
 * Each kernel takes numpy arrays through the buffer protocol (C-contiguous float64, or
 * int64 for indices), writes its results into arrays the caller allocated, and loops over
 * the poses outermost, so that one pose and a million are the same code and a pose's
 * numbers never depend on its batch. The Python side owns the model's constants and says
 * what every array is; the kernels hold only the sums. Every sum is written in one order,
 * and setup.py builds with floating-point contraction off: the same bits on every machine.
 *
 * Placements are 4 x 4 homogeneous matrices, row-major; wrenches are (force, moment).
 */
#ifndef BOOMKIT_KERNELS_H
#define BOOMKIT_KERNELS_H
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>

/* -- buffers ------------------------------------------------------------------------ */

typedef struct {
    Py_buffer view;
    int held;
} Buf;

/* Take obj as a C-contiguous buffer of 8-byte items: 'd' (float) or an int64 ('l'/'q').
 * count: the number of items expected, or -1 for any. */
static inline int take(PyObject *obj, Buf *b, int integer, int writable, Py_ssize_t count,
                const char *name) {
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    b->held = 0;
    if (PyObject_GetBuffer(obj, &b->view, flags) < 0) {
        PyErr_Format(PyExc_TypeError, "%s: expected a C-contiguous%s array", name,
                     writable ? " writable" : "");
        return -1;
    }
    b->held = 1;
    const char *f = b->view.format ? b->view.format : "B";
    if (*f == '<' || *f == '=' || *f == '@') f++;
    int ok = b->view.itemsize == 8 &&
             (integer ? (strcmp(f, "l") == 0 || strcmp(f, "q") == 0) : strcmp(f, "d") == 0);
    if (!ok) {
        PyErr_Format(PyExc_TypeError, "%s: expected %s items, got format '%s'", name,
                     integer ? "int64" : "float64", f);
        return -1;
    }
    if (count >= 0 && b->view.len / 8 != count) {
        PyErr_Format(PyExc_ValueError, "%s: expected %zd items, got %zd", name, count,
                     b->view.len / 8);
        return -1;
    }
    return 0;
}

static inline void release(Buf *bufs, int count) {
    for (int i = 0; i < count; i++)
        if (bufs[i].held) PyBuffer_Release(&bufs[i].view);
}

/* Take obj as a C-contiguous buffer of one-byte items: bool ('?'), int8 ('b') or uint8
 * ('B'); count: the number of items expected, or -1 for any. */
static inline int take_flags(PyObject *obj, Buf *b, int writable, Py_ssize_t count,
                             const char *name) {
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    b->held = 0;
    if (PyObject_GetBuffer(obj, &b->view, flags) < 0) {
        PyErr_Format(PyExc_TypeError, "%s: expected a C-contiguous%s bool array", name,
                     writable ? " writable" : "");
        return -1;
    }
    b->held = 1;
    const char *f = b->view.format ? b->view.format : "B";
    if (*f == '<' || *f == '=' || *f == '@' || *f == '|') f++;
    if (b->view.itemsize != 1 ||
        (strcmp(f, "?") != 0 && strcmp(f, "b") != 0 && strcmp(f, "B") != 0)) {
        PyErr_Format(PyExc_TypeError, "%s: expected bool items, got format '%s'", name, f);
        return -1;
    }
    if (count >= 0 && b->view.len != count) {
        PyErr_Format(PyExc_ValueError, "%s: expected %zd items, got %zd", name, count,
                     b->view.len);
        return -1;
    }
    return 0;
}

/* Take obj as a float64 array of ndim dimensions with any strides (views into larger
 * arrays are read in place); shape: the size wanted along each axis (< 0: any), or NULL. */
static inline int take_strided(PyObject *obj, Buf *b, int ndim, const Py_ssize_t *shape,
                               const char *name) {
    b->held = 0;
    if (PyObject_GetBuffer(obj, &b->view, PyBUF_STRIDED_RO | PyBUF_FORMAT) < 0) {
        PyErr_Clear();
        PyErr_Format(PyExc_TypeError, "%s: expected a float64 array", name);
        return -1;
    }
    b->held = 1;
    const char *f = b->view.format ? b->view.format : "B";
    if (*f == '<' || *f == '=' || *f == '@') f++;
    if (b->view.itemsize != 8 || strcmp(f, "d") != 0) {
        PyErr_Format(PyExc_TypeError, "%s: expected float64 items, got format '%s'", name, f);
        return -1;
    }
    if (b->view.ndim != ndim) {
        PyErr_Format(PyExc_ValueError, "%s: expected %d dimensions, got %d", name, ndim,
                     b->view.ndim);
        return -1;
    }
    if (shape)
        for (int d = 0; d < ndim; d++)
            if (shape[d] >= 0 && b->view.shape[d] != shape[d]) {
                PyErr_Format(PyExc_ValueError, "%s: expected %zd along axis %d, got %zd", name,
                             shape[d], d, b->view.shape[d]);
                return -1;
            }
    return 0;
}

#define D(b) ((double *)(b).view.buf)
#define L(b) ((const long long *)(b).view.buf)
#define ITEMS(b) ((b).view.len / 8)

/* -- small sums every kernel shares (each written once, in one order) ------------------- */

/* The item at index (i, j, k) of a strided buffer of up to three dimensions (unused
 * trailing indices 0). */
static inline double at3(const Buf *b, Py_ssize_t i, Py_ssize_t j, Py_ssize_t k) {
    const Py_ssize_t *st = b->view.strides;
    Py_ssize_t off = i * st[0];
    if (b->view.ndim > 1) off += j * st[1];
    if (b->view.ndim > 2) off += k * st[2];
    return *(const double *)((const char *)b->view.buf + off);
}

/* x clipped to [lo, hi] as numpy's clip: NaN stays NaN. */
static inline double clip(double x, double lo, double hi) {
    const double y = x < lo ? lo : x;
    return y > hi ? hi : y;
}

/* a . b of 3-vectors, left to right onto +0 (numpy's reduction: a sum of -0s is +0). */
static inline double dot3(const double *a, const double *b) {
    return ((a[0] * b[0] + a[1] * b[1]) + a[2] * b[2]) + 0.0;
}

static inline void cross3(const double *a, const double *b, double *out) {
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

/* out = R v, R the rotation of a placement m (4 x 4, row-major). */
static inline void rotate(const double *m, const double *v, double *out) {
    for (int r = 0; r < 3; r++)
        out[r] = (m[4 * r] * v[0] + m[4 * r + 1] * v[1]) + m[4 * r + 2] * v[2];
}

/* out = R^T v: a parent-frame vector in the frame of the placement m. */
static inline void rotate_back(const double *m, const double *v, double *out) {
    for (int c = 0; c < 3; c++) out[c] = (m[c] * v[0] + m[4 + c] * v[1]) + m[8 + c] * v[2];
}

/* out = R v, R (3 x 3, row-major), summed left to right. */
static inline void rotate3(const double *R, const double *v, double *out) {
    for (int r = 0; r < 3; r++)
        out[r] = (R[3 * r] * v[0] + R[3 * r + 1] * v[1]) + R[3 * r + 2] * v[2];
}

/* Rodrigues' coefficients sin t / t and (1 - cos t) / t^2 of a squared angle t2 [rad^2],
 * their series below t = 1e-8 rad, where the quotients lose their digits
 * (the one Rodrigues of the package: boomkit.kinematics.exp3 calls exp3_into below). */
static inline void rodrigues_terms(double t2, double *a, double *b) {
    if (t2 < 1e-16) {
        *a = 1.0 - t2 / 6.0;
        *b = 0.5 - t2 / 24.0;
    } else {
        const double t = sqrt(t2);
        *a = sin(t) / t;
        *b = (1.0 - cos(t)) / (t * t);
    }
}

/* R = exp([r]x) of the rotation vector r (Rodrigues): R = c I + a [r]x + b r r^T with
 * a = sin t / t, b = (1 - cos t) / t^2, c = 1 - b t^2, t = |r| (their series below t = 1e-8
 * rad, rodrigues_terms), entry by entry, into the 3 x 3 block of out whose rows are rs
 * apart (3: a rotation matrix; 4: the rotation of a placement). */
static inline void exp3_into(const double *r, double *out, int rs) {
    const double x = r[0], y = r[1], z = r[2];
    const double t2 = (x * x + y * y) + z * z;
    double a, b;
    rodrigues_terms(t2, &a, &b);
    const double c = 1.0 - b * t2;
    const double bx = b * x, by = b * y, bz = b * z, ax = a * x, ay = a * y, az = a * z;
    out[0] = c + bx * x;
    out[rs + 1] = c + by * y;
    out[2 * rs + 2] = c + bz * z;
    out[1] = bx * y - az;
    out[rs] = bx * y + az;
    out[2] = bx * z + ay;
    out[2 * rs] = bx * z - ay;
    out[rs + 2] = by * z - ax;
    out[2 * rs + 1] = by * z + ax;
}

/* -- small products ----------------------------------------------------------------- */

/* out = a b of placements (4 x 4, the last row 0 0 0 1); out may not alias a or b. */
static inline void compose44(const double *a, const double *b, double *out) {
    for (int r = 0; r < 3; r++) {
        const double *ar = a + 4 * r;
        for (int c = 0; c < 4; c++)
            out[4 * r + c] = ((ar[0] * b[c] + ar[1] * b[4 + c]) + ar[2] * b[8 + c]);
        out[4 * r + 3] += ar[3];
    }
    out[12] = 0.0;
    out[13] = 0.0;
    out[14] = 0.0;
    out[15] = 1.0;
}

/* The wrench w (6) in a child frame, moved by the child's placement m to its parent's
 * frame and added to acc (6): f' = R f, n' = R n + t x f'. */
static inline void add_moved(const double *m, const double *w, double *acc) {
    double f[3], n[3];
    for (int r = 0; r < 3; r++) {
        const double *mr = m + 4 * r;
        f[r] = (mr[0] * w[0] + mr[1] * w[1]) + mr[2] * w[2];
        n[r] = (mr[0] * w[3] + mr[1] * w[4]) + mr[2] * w[5];
    }
    const double tx = m[3], ty = m[7], tz = m[11];
    acc[0] += f[0];
    acc[1] += f[1];
    acc[2] += f[2];
    acc[3] += n[0] + (ty * f[2] - tz * f[1]);
    acc[4] += n[1] + (tz * f[0] - tx * f[2]);
    acc[5] += n[2] + (tx * f[1] - ty * f[0]);
}

/* The rotation vector of a rotation matrix (row-major 3 x 3), angles below pi: the trace
 * summed left to right, the series 1/2 + theta^2/12 below theta = 1e-8. NaN stays NaN. */
static inline void log3_one(const double *r, double *out) {
    const double trace = (r[0] + r[4]) + r[8];
    double c = (trace - 1.0) / 2.0;
    c = c < -1.0 ? -1.0 : c;
    c = c > 1.0 ? 1.0 : c;
    const double theta = acos(c);
    const double factor = theta < 1e-8 ? 0.5 + theta * theta / 12.0 : theta / (2.0 * sin(theta));
    out[0] = factor * (r[7] - r[5]);
    out[1] = factor * (r[2] - r[6]);
    out[2] = factor * (r[3] - r[1]);
}

/* A frame's errors from its target: e = p_t - p and its length, o = log3(r_t r^T) and its
 * length (positions (3), rotations row-major 3 x 3). */
static inline void frame_error(const double *pt, const double *rt, const double *p,
                               const double *r, double *e, double *e_norm, double *o,
                               double *o_norm) {
    double rel[9];
    for (int i = 0; i < 3; i++) e[i] = pt[i] - p[i];
    *e_norm = sqrt((e[0] * e[0] + e[1] * e[1]) + e[2] * e[2]);
    /* r_t r^T: row i of r_t with row j of r. */
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            rel[3 * i + j] =
                (rt[3 * i] * r[3 * j] + rt[3 * i + 1] * r[3 * j + 1]) + rt[3 * i + 2] * r[3 * j + 2];
    log3_one(rel, o);
    *o_norm = sqrt((o[0] * o[0] + o[1] * o[1]) + o[2] * o[2]);
}

#ifndef BOOMKIT_KERNELS_DIGEST
#define BOOMKIT_KERNELS_DIGEST "unknown"
#endif

/* The module object, with DIGEST (the digest of its sources setup.py compiled in). */
static inline PyObject *boomkit_module(struct PyModuleDef *def) {
    PyObject *m = PyModule_Create(def);
    if (m && PyModule_AddStringConstant(m, "DIGEST", BOOMKIT_KERNELS_DIGEST) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}

#endif
