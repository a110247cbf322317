/* The rigid kinematics and statics of a Pinocchio model's joints, for n poses at once
 * (boomkit.kinematics.VectorKinematics reads the model and calls these), and the errors
 * of frames from their targets (boomkit.kinematics.log3, frame_errors).
 */
#include "_kernels.h"

/* -- rigid kinematics --------------------------------------------------------------- */

/* placements(q, column, revolute, axis, placement0, parents, liMi, oMi)
 *
 * q (n, nv); column, revolute, parents (nj,) int64; axis (nj, 3) the joint's unit axis
 * (angular for a revolute joint, linear for a prismatic one); placement0 (nj, 4, 4)
 * Pinocchio's jointPlacements; liMi, oMi (n, nj, 4, 4), written (the universe's too).
 * liMi[i] = placement0[i] M(q_i) with M = exp(q [a]x) or the translation q a;
 * oMi[i] = oMi[parent] liMi[i]. Returns whether every value of q is finite. */
static PyObject *placements(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 8) {
        PyErr_SetString(PyExc_TypeError, "placements takes 8 arrays");
        return NULL;
    }
    Buf b[8];
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    if (take(args[5], &b[5], 1, 0, -1, "parents") < 0) goto done;
    const Py_ssize_t nj = ITEMS(b[5]);
    if (take(args[1], &b[1], 1, 0, nj, "column") < 0 ||
        take(args[2], &b[2], 1, 0, nj, "revolute") < 0 ||
        take(args[3], &b[3], 0, 0, 3 * nj, "axis") < 0 ||
        take(args[4], &b[4], 0, 0, 16 * nj, "placement0") < 0 ||
        take(args[0], &b[0], 0, 0, -1, "q") < 0)
        goto done;
    const Py_ssize_t nv = b[0].view.ndim == 2 ? b[0].view.shape[1] : -1;
    if (nv < 0) {
        PyErr_SetString(PyExc_ValueError, "q: expected an (n, nv) array");
        goto done;
    }
    const Py_ssize_t n = b[0].view.shape[0];
    if (take(args[6], &b[6], 0, 1, n * nj * 16, "liMi") < 0 ||
        take(args[7], &b[7], 0, 1, n * nj * 16, "oMi") < 0)
        goto done;
    const long long *column = L(b[1]), *revolute = L(b[2]), *parents = L(b[5]);
    for (Py_ssize_t i = 1; i < nj; i++)
        if (column[i] < 0 || column[i] >= nv || parents[i] < 0 || parents[i] >= i) {
            PyErr_SetString(PyExc_ValueError, "column or parents out of range");
            goto done;
        }
    const double *q = D(b[0]), *axis = D(b[3]), *p0 = D(b[4]);
    double *liMi = D(b[6]), *oMi = D(b[7]);
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t k = 0; k < n; k++) {
        double *li = liMi + k * nj * 16, *oi = oMi + k * nj * 16;
        const double *qk = q + k * nv;
        memset(li, 0, 16 * sizeof(double));
        li[0] = li[5] = li[10] = li[15] = 1.0;
        memcpy(oi, li, 16 * sizeof(double));
        for (Py_ssize_t i = 1; i < nj; i++) {
            const double *a = axis + 3 * i;
            const double v = qk[column[i]];
            double m[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
            if (revolute[i]) {
                /* Rodrigues: I + sin q [a]x + (1 - cos q) [a]x^2. */
                const double s = sin(v), c1 = 1.0 - cos(v);
                const double K[9] = {0, -a[2], a[1], a[2], 0, -a[0], -a[1], a[0], 0};
                for (int r = 0; r < 3; r++)
                    for (int c = 0; c < 3; c++) {
                        const double k2 = (K[3 * r] * K[c] + K[3 * r + 1] * K[3 + c]) +
                                          K[3 * r + 2] * K[6 + c];
                        m[4 * r + c] = ((r == c ? 1.0 : 0.0) + s * K[3 * r + c]) + c1 * k2;
                    }
            } else {
                m[3] = v * a[0];
                m[7] = v * a[1];
                m[11] = v * a[2];
            }
            compose44(p0 + 16 * i, m, li + 16 * i);
            compose44(oi + 16 * parents[i], li + 16 * i, oi + 16 * i);
        }
    }
    Py_END_ALLOW_THREADS
    {
        /* Whether every joint value is a finite number (the engine refuses the rest). */
        int finite = 1;
        for (Py_ssize_t i = 0; i < n * nv; i++) finite &= isfinite(q[i]) != 0;
        result = PyBool_FromLong(finite);
    }
done:
    release(b, 8);
    return result;
}

/* -- rigid statics ------------------------------------------------------------------ */

/* statics(liMi, oMi, gravity, mass, com, subspace, column, parents, fext,
 *         gravity_torque, static_torque, wrench)
 *
 * Pinocchio's RNEA at rest: every body "accelerates" at -g, its wrench (m a, m c x a)
 * with a = -R^T g in its own frame; the wrenches summed from the leaves to the root.
 * liMi, oMi (n, nj, 4, 4); gravity (3,); mass (nj,); com (nj, 3); subspace (nj, 6);
 * column, parents (nj,) int64; fext (n, nj, 6) the external wrenches on each body in
 * its frame, or None. Written: gravity_torque and static_torque (n, nv), wrench (n, nj,
 * 6), the wrench each joint transmits (the gravity's less the external one's; the
 * universe's zero). Without fext, static_torque is gravity_torque. */
static PyObject *statics(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 12) {
        PyErr_SetString(PyExc_TypeError, "statics takes 12 arguments");
        return NULL;
    }
    Buf b[12];
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    double *scratch = NULL;
    if (take(args[7], &b[7], 1, 0, -1, "parents") < 0) goto done;
    const Py_ssize_t nj = ITEMS(b[7]);
    if (take(args[0], &b[0], 0, 0, -1, "liMi") < 0) goto done;
    const Py_ssize_t n = ITEMS(b[0]) / (16 * nj);
    if (n * 16 * nj != ITEMS(b[0])) {
        PyErr_SetString(PyExc_ValueError, "liMi: expected (n, njoints, 4, 4)");
        goto done;
    }
    const int external = args[8] != Py_None;
    if (take(args[1], &b[1], 0, 0, n * nj * 16, "oMi") < 0 ||
        take(args[2], &b[2], 0, 0, 3, "gravity") < 0 ||
        take(args[3], &b[3], 0, 0, nj, "mass") < 0 ||
        take(args[4], &b[4], 0, 0, 3 * nj, "com") < 0 ||
        take(args[5], &b[5], 0, 0, 6 * nj, "subspace") < 0 ||
        take(args[6], &b[6], 1, 0, nj, "column") < 0 ||
        (external && take(args[8], &b[8], 0, 0, n * nj * 6, "fext") < 0) ||
        take(args[9], &b[9], 0, 1, -1, "gravity_torque") < 0)
        goto done;
    const Py_ssize_t nv = b[9].view.ndim == 2 ? b[9].view.shape[1] : -1;
    if (nv < 0 || nv * n != ITEMS(b[9]) ||
        take(args[10], &b[10], 0, 1, n * nv, "static_torque") < 0 ||
        take(args[11], &b[11], 0, 1, n * nj * 6, "wrench") < 0)
        goto done;
    const long long *column = L(b[6]), *parents = L(b[7]);
    for (Py_ssize_t i = 1; i < nj; i++)
        if (column[i] < 0 || column[i] >= nv || parents[i] < 0 || parents[i] >= i) {
            PyErr_SetString(PyExc_ValueError, "column or parents out of range");
            goto done;
        }
    scratch = PyMem_Malloc(sizeof(double) * 6 * (nj > 0 ? nj : 1));
    if (!scratch) {
        PyErr_NoMemory();
        goto done;
    }
    const double *liMi = D(b[0]), *oMi = D(b[1]), *g = D(b[2]), *mass = D(b[3]);
    const double *com = D(b[4]), *sub = D(b[5]);
    const double *fext = external ? D(b[8]) : NULL;
    double *gt = D(b[9]), *st = D(b[10]), *wrench = D(b[11]);
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t k = 0; k < n; k++) {
        const double *li = liMi + k * nj * 16, *oi = oMi + k * nj * 16;
        double *w = wrench + k * nj * 6;
        memset(w, 0, 6 * sizeof(double));
        for (Py_ssize_t i = 1; i < nj; i++) {
            const double *R = oi + 16 * i, *c = com + 3 * i;
            double *wi = w + 6 * i;
            for (int r = 0; r < 3; r++) {
                const double up = -((R[r] * g[0] + R[4 + r] * g[1]) + R[8 + r] * g[2]);
                wi[r] = mass[i] * up;
            }
            wi[3] = c[1] * wi[2] - c[2] * wi[1];
            wi[4] = c[2] * wi[0] - c[0] * wi[2];
            wi[5] = c[0] * wi[1] - c[1] * wi[0];
        }
        for (Py_ssize_t i = nj - 1; i > 0; i--)
            if (parents[i] > 0) add_moved(li + 16 * i, w + 6 * i, w + 6 * parents[i]);
        double *gk = gt + k * nv, *sk = st + k * nv;
        for (Py_ssize_t i = 1; i < nj; i++) {
            const double *s = sub + 6 * i, *wi = w + 6 * i;
            gk[column[i]] = ((((s[0] * wi[0] + s[1] * wi[1]) + s[2] * wi[2]) + s[3] * wi[3]) +
                             s[4] * wi[4]) +
                            s[5] * wi[5];
        }
        if (!external) {
            memcpy(sk, gk, nv * sizeof(double));
            continue;
        }
        const double *fk = fext + k * nj * 6;
        memset(scratch, 0, 6 * sizeof(double));
        memcpy(scratch + 6, fk + 6, 6 * (nj - 1) * sizeof(double));
        for (Py_ssize_t i = nj - 1; i > 0; i--)
            if (parents[i] > 0) add_moved(li + 16 * i, scratch + 6 * i, scratch + 6 * parents[i]);
        for (Py_ssize_t i = 1; i < nj; i++) {
            const double *s = sub + 6 * i;
            double *wi = w + 6 * i;
            for (int j = 0; j < 6; j++) wi[j] -= scratch[6 * i + j];
            sk[column[i]] = ((((s[0] * wi[0] + s[1] * wi[1]) + s[2] * wi[2]) + s[3] * wi[3]) +
                             s[4] * wi[4]) +
                            s[5] * wi[5];
        }
    }
    Py_END_ALLOW_THREADS
    Py_INCREF(Py_None);
    result = Py_None;
done:
    PyMem_Free(scratch);
    release(b, 12);
    return result;
}

/* -- rotations ---------------------------------------------------------------------- */

/* One map of fixed-size items, (n, in) -> (n, out), applied item by item: the wrapper
 * exp3 and log3 share (name: the function's, for its errors). */
typedef void (*ItemMap)(const double *in, double *out);

static PyObject *map_items(PyObject *const *args, Py_ssize_t nargs, const char *name,
                           Py_ssize_t in_size, Py_ssize_t out_size, ItemMap map) {
    if (nargs != 2) {
        PyErr_Format(PyExc_TypeError, "%s takes 2 arrays", name);
        return NULL;
    }
    Buf b[2];
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    if (take(args[0], &b[0], 0, 0, -1, "in") < 0) goto done;
    const Py_ssize_t n = ITEMS(b[0]) / in_size;
    if (n * in_size != ITEMS(b[0]) || take(args[1], &b[1], 0, 1, out_size * n, "out") < 0)
        goto done;
    {
        const double *in = D(b[0]);
        double *out = D(b[1]);
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t k = 0; k < n; k++) map(in + in_size * k, out + out_size * k);
        Py_END_ALLOW_THREADS
    }
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(b, 2);
    return result;
}

static void exp3_item(const double *r, double *out) { exp3_into(r, out, 3); }

/* exp3(r, out): rotation vectors r (n, 3) [rad]; written their rotations (n, 3, 3). */
static PyObject *exp3(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    return map_items(args, nargs, "exp3", 3, 9, exp3_item);
}

/* -- frame errors ------------------------------------------------------------------- */

/* log3(rot, out): rot (n, 3, 3); written out (n, 3). */
static PyObject *log3(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    return map_items(args, nargs, "log3", 9, 3, log3_one);
}

/* frame_errors(p_t, r_t, p, r, e_p, e_p_norm, e_o, e_o_norm): positions (n, 3) and
 * rotations (n, 3, 3) of targets and of frames; written the position errors e_p = p_t - p
 * (n, 3), the orientation errors e_o = log3(r_t r^T) (n, 3) and their lengths (n,). */
static PyObject *frame_errors(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 8) {
        PyErr_SetString(PyExc_TypeError, "frame_errors takes 8 arrays");
        return NULL;
    }
    Buf b[8];
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    if (take(args[0], &b[0], 0, 0, -1, "p_t") < 0) goto done;
    const Py_ssize_t n = ITEMS(b[0]) / 3;
    if (n * 3 != ITEMS(b[0]) || take(args[1], &b[1], 0, 0, 9 * n, "r_t") < 0 ||
        take(args[2], &b[2], 0, 0, 3 * n, "p") < 0 || take(args[3], &b[3], 0, 0, 9 * n, "r") < 0 ||
        take(args[4], &b[4], 0, 1, 3 * n, "e_p") < 0 ||
        take(args[5], &b[5], 0, 1, n, "e_p_norm") < 0 ||
        take(args[6], &b[6], 0, 1, 3 * n, "e_o") < 0 ||
        take(args[7], &b[7], 0, 1, n, "e_o_norm") < 0)
        goto done;
    {
        const double *pt = D(b[0]), *rt = D(b[1]), *p = D(b[2]), *r = D(b[3]);
        double *ep = D(b[4]), *epn = D(b[5]), *eo = D(b[6]), *eon = D(b[7]);
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t k = 0; k < n; k++) {
            frame_error(pt + 3 * k, rt + 9 * k, p + 3 * k, r + 9 * k, ep + 3 * k, epn + k,
                        eo + 3 * k, eon + k);
        }
        Py_END_ALLOW_THREADS
    }
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(b, 8);
    return result;
}

/* -- a state's measures --------------------------------------------------------------- */

/* measures(endpoint_rigid, endpoint_deflected, tip_rotation_vector, spans, fraction,
 *          rotation_limit, deviation, largest_rotation, boom_length, implausible)
 *
 * Endpoints (n, 3), the links' own tip rotation vectors (n, l, 3) and spans (n, l);
 * written |deflected - rigid| (n,), the largest |rotation vector| (n,; 0 without
 * links), the spans added up (n,; infinity without links), and the rule of an
 * implausible deflection (n,) bool: a deviation beyond fraction x the boom's length, a
 * rotation beyond rotation_limit [rad], or either not finite (boomkit.states).
 * Sums left to right, as numpy's reductions of so few numbers; NaN propagates. */
static PyObject *measures(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 10) {
        PyErr_SetString(PyExc_TypeError, "measures takes 10 arguments");
        return NULL;
    }
    Buf b[8];
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    const double fraction = PyFloat_AsDouble(args[4]), limit = PyFloat_AsDouble(args[5]);
    if (PyErr_Occurred()) return NULL;
    if (take(args[0], &b[0], 0, 0, -1, "endpoint_rigid") < 0) goto done;
    const Py_ssize_t n = ITEMS(b[0]) / 3;
    if (take(args[3], &b[3], 0, 0, -1, "spans") < 0) goto done;
    const Py_ssize_t l = n ? ITEMS(b[3]) / n : 0;
    if (n * 3 != ITEMS(b[0]) || l * n != ITEMS(b[3]) ||
        take(args[1], &b[1], 0, 0, 3 * n, "endpoint_deflected") < 0 ||
        take(args[2], &b[2], 0, 0, 3 * n * l, "tip_rotation_vector") < 0 ||
        take(args[6], &b[4], 0, 1, n, "deviation") < 0 ||
        take(args[7], &b[5], 0, 1, n, "largest_rotation") < 0 ||
        take(args[8], &b[6], 0, 1, n, "boom_length") < 0 ||
        take_flags(args[9], &b[7], 1, n, "implausible") < 0)
        goto done;
    {
        const double *er = D(b[0]), *ed = D(b[1]), *rv = D(b[2]), *sp = D(b[3]);
        double *dev = D(b[4]), *rot = D(b[5]), *len = D(b[6]);
        unsigned char *bad = (unsigned char *)b[7].view.buf;
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t k = 0; k < n; k++) {
            const double x = ed[3 * k] - er[3 * k], y = ed[3 * k + 1] - er[3 * k + 1],
                         z = ed[3 * k + 2] - er[3 * k + 2];
            dev[k] = sqrt((x * x + y * y) + z * z);
            double largest = 0.0, total = l ? 0.0 : INFINITY;
            for (Py_ssize_t i = 0; i < l; i++) {
                const double *v = rv + 3 * (k * l + i);
                const double r = sqrt((v[0] * v[0] + v[1] * v[1]) + v[2] * v[2]);
                if (i == 0 || r > largest || isnan(r)) largest = isnan(largest) ? largest : r;
                total += sp[k * l + i];
            }
            rot[k] = largest;
            len[k] = total;
            bad[k] = (unsigned char)(dev[k] > fraction * total || largest > limit ||
                                     !isfinite(dev[k]) || !isfinite(largest));
        }
        Py_END_ALLOW_THREADS
    }
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(b, 8);
    return result;
}

/* -- module ------------------------------------------------------------------------- */

static PyMethodDef methods[] = {
    {"placements", (PyCFunction)(void (*)(void))placements, METH_FASTCALL,
     "placements(q, column, revolute, axis, placement0, parents, liMi, oMi): the joints' "
     "placements in their parents' frames and in the base's, written into liMi and oMi; "
     "whether q is finite."},
    {"statics", (PyCFunction)(void (*)(void))statics, METH_FASTCALL,
     "statics(liMi, oMi, gravity, mass, com, subspace, column, parents, fext, "
     "gravity_torque, static_torque, wrench): RNEA at rest, written into the last three."},
    {"exp3", (PyCFunction)(void (*)(void))exp3, METH_FASTCALL,
     "exp3(r, out): rotations of rotation vectors, written into out."},
    {"log3", (PyCFunction)(void (*)(void))log3, METH_FASTCALL,
     "log3(rot, out): rotation vectors of rotation matrices, written into out."},
    {"frame_errors", (PyCFunction)(void (*)(void))frame_errors, METH_FASTCALL,
     "frame_errors(p_t, r_t, p, r, e_p, e_p_norm, e_o, e_o_norm): the position and "
     "orientation errors of frames from their targets, and their lengths."},
    {"measures", (PyCFunction)(void (*)(void))measures, METH_FASTCALL,
     "measures(endpoint_rigid, endpoint_deflected, tip_rotation_vector, spans, fraction, "
     "rotation_limit, deviation, largest_rotation, boom_length, implausible): a state's "
     "deviations, largest own tip rotations, boom lengths and implausible poses."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "boomkit._kernels",
    "boomkit's compiled kernels (see boomkit/_kernels.c).", -1,
    methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__kernels(void) { return boomkit_module(&module); }
