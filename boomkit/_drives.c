/* The joints' drives, for n poses at once: the cylinders' geometry and forces, the
 * attachments carried by the bent links, the joints' turns and what is reported
 * (boomkit.statics and boomkit.drives read the load case and call these).
 *
 * Signs as boomkit/drives.py says: a cylinder's force F is compression positive, along
 * d = (B - A)/|B - A| from its base A to its rod end B; a joint's holding torque tau is
 * about its axis a; a compliant joint turns by -tau/k.
 *
 * The attachments of the cylinders that ride on bending links are described by
 *   slots (a, 4) int64: the link (an index into the responses), the site (an index into
 *       that link's sections), the cylinder, 1 for its rod end or 0 for its base;
 *   geometry (a, 15): the point in the link's beam frame (3), in its joint's frame (3),
 *       and the link's jRb (3 x 3, row-major);
 *   fixed (2, m, 3): every cylinder's rod end (in its driven joint's frame) and base (in
 *       its parent joint's) on the rigid links, where no attachment rides.
 * A response is the (x (n, s), disp (n, s, 3), rot (n, s, 3)) of one link, beam frame,
 * float64 with any strides (they are views into the theory's arrays).
 */
#include "_kernels.h"

/* The leading dimension of a buffer taken as (n, ...) with ndim dimensions, or -1. */
static Py_ssize_t leading(const Buf *b, int ndim, const char *name) {
    if (b->view.ndim != ndim || b->view.shape == NULL) {
        PyErr_Format(PyExc_ValueError, "%s: expected %d dimensions, got %d", name, ndim,
                     b->view.ndim);
        return -1;
    }
    return b->view.shape[0];
}

/* -- the drives' forces ------------------------------------------------------------- */

/* A rigid cylinder: its direction in its driven joint's frame (3) and its length, from
 * the joint's placement in its parent's (4 x 4), its rod end and base. */
static inline void rigid_cylinder(const double *place, const double *rod, const double *base,
                                  double *direction, double *length) {
    double chord[3], unit[3];
    rotate(place, rod, chord);
    for (int r = 0; r < 3; r++) chord[r] += place[4 * r + 3] - base[r];
    *length = sqrt(dot3(chord, chord));
    for (int r = 0; r < 3; r++) unit[r] = chord[r] / *length;
    rotate_back(place, unit, direction);  /* d_c = R^T d_p */
}

/* Every cylinder's force, lever arm, wrench and dead-centre flag, and every compliant
 * joint's torque, at one pose. A cylinder with no lever arm (|lever| < dead * length, or
 * NaN: its two ends meet) holds a placeholder zero force and is flagged. */
static void pose_forces(Py_ssize_t m, Py_ssize_t mc, const double *wrench, const double *direction,
                        const double *rod, const double *length, const double *axes,
                        const long long *joints, const long long *compliant,
                        const double *subspaces, double dead, double *force, double *lever,
                        double *held, double *torque, unsigned char *weak) {
    for (Py_ssize_t c = 0; c < m; c++) {
        const double *d = direction + 3 * c, *b = rod + 3 * c, *a = axes + 3 * c;
        double arm[3], push[3];
        cross3(a, b, arm);
        const double l = dot3(d, arm);
        const int w = !(fabs(l) >= dead * length[c]);
        const double t = dot3(wrench + 6 * joints[c] + 3, a);
        const double f = w ? 0.0 : t / l;
        for (int r = 0; r < 3; r++) push[r] = f * d[r];
        double *h = held + 6 * c;
        h[0] = push[0];
        h[1] = push[1];
        h[2] = push[2];
        cross3(b, push, h + 3);
        lever[c] = l;
        force[c] = f;
        weak[c] = (unsigned char)w;
    }
    for (Py_ssize_t c = 0; c < mc; c++) {
        const double *s = subspaces + 6 * c, *wi = wrench + 6 * compliant[c];
        torque[c] = ((((s[0] * wi[0] + s[1] * wi[1]) + s[2] * wi[2]) + s[3] * wi[3]) +
                     s[4] * wi[4]) +
                    s[5] * wi[5];
    }
}

/* What every force kernel reads: the joints' wrenches and the drives' constants. */
typedef struct {
    Py_ssize_t n, nj, m, mc;
    const double *wrench, *axes, *subspaces;
    const long long *joints, *compliant;
    double dead;
} Drives;

/* Take wrench (n, nj, 6), axes (m, 3), joints (m,), compliant (mc,), subspaces (mc, 6)
 * and the dead-centre fraction: bufs[0..4]. n and nj as the caller knows them (-1: from
 * wrench). */
static int take_drives(PyObject *const *args, Buf *b, Drives *k) {
    if (take(args[0], &b[0], 0, 0, -1, "wrench") < 0 || take(args[1], &b[1], 0, 0, -1, "axes") < 0 ||
        take(args[2], &b[2], 1, 0, -1, "joints") < 0 ||
        take(args[3], &b[3], 1, 0, -1, "compliant") < 0)
        return -1;
    k->m = ITEMS(b[2]);
    k->mc = ITEMS(b[3]);
    if (ITEMS(b[1]) != 3 * k->m) {
        PyErr_SetString(PyExc_ValueError, "axes: expected one axis (3) per cylinder");
        return -1;
    }
    if (take(args[4], &b[4], 0, 0, 6 * k->mc, "subspaces") < 0) return -1;
    const Py_ssize_t n = leading(&b[0], 3, "wrench");
    if (n < 0) return -1;
    if (b[0].view.shape[2] != 6) {
        PyErr_SetString(PyExc_ValueError, "wrench: expected (n, joints, 6)");
        return -1;
    }
    if (k->n >= 0 && n != k->n) {
        PyErr_SetString(PyExc_ValueError, "wrench: another number of poses than the placements");
        return -1;
    }
    k->n = n;
    k->nj = b[0].view.shape[1];
    k->dead = PyFloat_AsDouble(args[5]);
    if (k->dead == -1.0 && PyErr_Occurred()) return -1;
    k->wrench = D(b[0]);
    k->axes = D(b[1]);
    k->joints = L(b[2]);
    k->compliant = L(b[3]);
    k->subspaces = D(b[4]);
    for (Py_ssize_t c = 0; c < k->m; c++)
        if (k->joints[c] < 1 || k->joints[c] >= k->nj) {
            PyErr_SetString(PyExc_ValueError, "joints: out of range");
            return -1;
        }
    for (Py_ssize_t c = 0; c < k->mc; c++)
        if (k->compliant[c] < 1 || k->compliant[c] >= k->nj) {
            PyErr_SetString(PyExc_ValueError, "compliant: out of range");
            return -1;
        }
    return 0;
}

/* The outputs force, lever (n, m), held (n, m, 6), torque (n, mc), dead (n, m) bool. */
static int take_outputs(PyObject *const *args, Buf *b, const Drives *k) {
    const Py_ssize_t n = k->n, m = k->m;
    if (take(args[0], &b[0], 0, 1, n * m, "force") < 0 ||
        take(args[1], &b[1], 0, 1, n * m, "lever") < 0 ||
        take(args[2], &b[2], 0, 1, n * m * 6, "held") < 0 ||
        take(args[3], &b[3], 0, 1, n * k->mc, "torque") < 0 ||
        take_flags(args[4], &b[4], 1, n * m, "dead") < 0)
        return -1;
    return 0;
}

static void forces_at(const Drives *k, Py_ssize_t i, const double *direction, const double *rod,
                      const double *length, Buf *out) {
    const Py_ssize_t m = k->m;
    pose_forces(m, k->mc, k->wrench + i * k->nj * 6, direction, rod, length, k->axes, k->joints,
                k->compliant, k->subspaces, k->dead, D(out[0]) + i * m, D(out[1]) + i * m,
                D(out[2]) + i * m * 6, D(out[3]) + i * k->mc,
                (unsigned char *)out[4].view.buf + i * m);
}

/* forces(wrench, axes, joints, compliant, subspaces, dead, direction, rod, length,
 *        force, lever, held, torque, dead_flags)
 *
 * The drives' forces from given cylinder geometry: direction, rod (n, m, 3) in the driven
 * joints' frames, length (n, m) the rigid lengths the dead-centre test scales by. */
static PyObject *forces(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 14) {
        PyErr_SetString(PyExc_TypeError, "forces takes 14 arguments");
        return NULL;
    }
    Buf b[13];
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    Drives k = {.n = -1};
    if (take_drives(args, b, &k) < 0) goto done;
    const Py_ssize_t n = k.n, m = k.m;
    if (take(args[6], &b[5], 0, 0, n * m * 3, "direction") < 0 ||
        take(args[7], &b[6], 0, 0, n * m * 3, "rod") < 0 ||
        take(args[8], &b[7], 0, 0, n * m, "length") < 0 || take_outputs(args + 9, b + 8, &k) < 0)
        goto done;
    const double *direction = D(b[5]), *rod = D(b[6]), *length = D(b[7]);
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < n; i++)
        forces_at(&k, i, direction + 3 * m * i, rod + 3 * m * i, length + m * i, b + 8);
    Py_END_ALLOW_THREADS
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(b, 13);
    return result;
}

/* cylinders(liMi, joints, fixed, direction, length)
 *
 * The cylinders on the rigid boom: liMi (n, nj, 4, 4); joints (m,) the driven joints;
 * fixed (2, m, 3); direction (n, m, 3) in the driven joints' frames and length (n, m),
 * written. */
static PyObject *cylinders(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 5) {
        PyErr_SetString(PyExc_TypeError, "cylinders takes 5 arrays");
        return NULL;
    }
    Buf b[5];
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    if (take(args[0], &b[0], 0, 0, -1, "liMi") < 0 || take(args[1], &b[1], 1, 0, -1, "joints") < 0)
        goto done;
    const Py_ssize_t n = leading(&b[0], 4, "liMi"), m = ITEMS(b[1]);
    if (n < 0) goto done;
    const Py_ssize_t nj = b[0].view.shape[1];
    if (take(args[2], &b[2], 0, 0, 6 * m, "fixed") < 0 ||
        take(args[3], &b[3], 0, 1, n * m * 3, "direction") < 0 ||
        take(args[4], &b[4], 0, 1, n * m, "length") < 0)
        goto done;
    const long long *joints = L(b[1]);
    for (Py_ssize_t c = 0; c < m; c++)
        if (joints[c] < 1 || joints[c] >= nj) {
            PyErr_SetString(PyExc_ValueError, "joints: out of range");
            goto done;
        }
    const double *liMi = D(b[0]), *fixed = D(b[2]);
    double *direction = D(b[3]), *length = D(b[4]);
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < n; i++)
        for (Py_ssize_t c = 0; c < m; c++)
            rigid_cylinder(liMi + (i * nj + joints[c]) * 16, fixed + 3 * c, fixed + 3 * (m + c),
                           direction + 3 * (i * m + c), length + i * m + c);
    Py_END_ALLOW_THREADS
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(b, 5);
    return result;
}

/* rigid(wrench, axes, joints, compliant, subspaces, dead, liMi, fixed,
 *       direction, rod, length, force, lever, held, torque, dead_flags)
 *
 * cylinders() and forces() in one: the drives' forces on the rigid boom; rod (n, m, 3)
 * is written with the rigid rod ends. */
static PyObject *rigid(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 16) {
        PyErr_SetString(PyExc_TypeError, "rigid takes 16 arguments");
        return NULL;
    }
    Buf b[15];
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    Drives k = {.n = -1};
    if (take(args[6], &b[5], 0, 0, -1, "liMi") < 0) goto done;
    k.n = leading(&b[5], 4, "liMi");
    if (k.n < 0 || take_drives(args, b, &k) < 0) goto done;
    const Py_ssize_t n = k.n, m = k.m, nj = k.nj;
    if (b[5].view.shape[1] != nj) {
        PyErr_SetString(PyExc_ValueError, "liMi: another number of joints than the wrenches");
        goto done;
    }
    if (take(args[7], &b[6], 0, 0, 6 * m, "fixed") < 0 ||
        take(args[8], &b[7], 0, 1, n * m * 3, "direction") < 0 ||
        take(args[9], &b[8], 0, 1, n * m * 3, "rod") < 0 ||
        take(args[10], &b[9], 0, 1, n * m, "length") < 0 ||
        take_outputs(args + 11, b + 10, &k) < 0)
        goto done;
    const double *liMi = D(b[5]), *fixed = D(b[6]);
    double *direction = D(b[7]), *rod = D(b[8]), *length = D(b[9]);
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < n; i++) {
        double *di = direction + 3 * m * i, *ri = rod + 3 * m * i, *li = length + m * i;
        for (Py_ssize_t c = 0; c < m; c++) {
            rigid_cylinder(liMi + (i * nj + k.joints[c]) * 16, fixed + 3 * c, fixed + 3 * (m + c),
                           di + 3 * c, li + c);
            memcpy(ri + 3 * c, fixed + 3 * c, 3 * sizeof(double));
        }
        forces_at(&k, i, di, ri, li, b + 10);
    }
    Py_END_ALLOW_THREADS
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(b, 15);
    return result;
}

/* -- the attachments on the bent links ---------------------------------------------- */

typedef struct {
    Py_ssize_t count, links, m;
    const long long *slots;
    const double *geometry, *fixed;
    Buf *bufs;  /* 3 per link: x, disp, rot (held only for the links attachments ride on) */
    Py_ssize_t *sites;  /* per link: its sections */
} Riding;

static void drop_riding(Riding *r) {
    if (r->bufs) release(r->bufs, (int)(3 * r->links));
    PyMem_Free(r->bufs);
    PyMem_Free(r->sites);
    r->bufs = NULL;
    r->sites = NULL;
}

/* Take responses (a sequence of (x, disp, rot)), slots, geometry and fixed for n poses
 * of m cylinders. */
static int take_riding(PyObject *responses, PyObject *slots, PyObject *geometry, PyObject *fixed,
                       Py_ssize_t n, Py_ssize_t m, Buf *b, Riding *r) {
    memset(r, 0, sizeof *r);
    r->m = m;
    if (take(slots, &b[0], 1, 0, -1, "slots") < 0) return -1;
    if (ITEMS(b[0]) % 4) {
        PyErr_SetString(PyExc_ValueError, "slots: expected (a, 4)");
        return -1;
    }
    r->count = ITEMS(b[0]) / 4;
    if (take(geometry, &b[1], 0, 0, 15 * r->count, "geometry") < 0 ||
        take(fixed, &b[2], 0, 0, 6 * m, "fixed") < 0)
        return -1;
    r->slots = L(b[0]);
    r->geometry = D(b[1]);
    r->fixed = D(b[2]);
    PyObject *seq = PySequence_Fast(responses, "responses: expected a sequence");
    if (!seq) return -1;
    r->links = PySequence_Fast_GET_SIZE(seq);
    r->bufs = PyMem_Calloc(3 * (size_t)(r->links ? r->links : 1), sizeof(Buf));
    r->sites = PyMem_Calloc((size_t)(r->links ? r->links : 1), sizeof(Py_ssize_t));
    int status = -1;
    if (!r->bufs || !r->sites) {
        PyErr_NoMemory();
        goto done;
    }
    for (Py_ssize_t a = 0; a < r->count; a++) {
        const long long *s = r->slots + 4 * a;
        if (s[0] < 0 || s[0] >= r->links || s[1] < 0 || s[2] < 0 || s[2] >= m) {
            PyErr_SetString(PyExc_ValueError, "slots: out of range");
            goto done;
        }
        Buf *lb = r->bufs + 3 * s[0];
        if (!lb[0].held) {
            PyObject *resp = PySequence_Fast_GET_ITEM(seq, s[0]);
            static const char *names[3] = {"response x", "response disp", "response rot"};
            static const int dims[3] = {2, 3, 3};
            for (int j = 0; j < 3; j++) {
                PyObject *item = PySequence_GetItem(resp, j);
                if (!item) goto done;
                const int bad = take_strided(item, &lb[j], dims[j], NULL, names[j]);
                Py_DECREF(item);
                if (bad < 0) goto done;
            }
            const Py_ssize_t *x = lb[0].view.shape, *u = lb[1].view.shape, *w = lb[2].view.shape;
            if (x[0] != n || u[0] != n || w[0] != n || u[1] != x[1] || w[1] != x[1] || u[2] != 3 ||
                w[2] != 3) {
                PyErr_SetString(PyExc_ValueError,
                                "responses: expected x (n, s), disp and rot (n, s, 3)");
                goto done;
            }
            r->sites[s[0]] = lb[0].view.shape[1];
        }
        if (s[1] >= r->sites[s[0]]) {
            PyErr_SetString(PyExc_ValueError, "slots: a site beyond its link's sections");
            goto done;
        }
    }
    status = 0;
done:
    Py_DECREF(seq);
    return status;
}

/* Pose i's rod ends (m, 3), in their driven joints' frames, and bases (m, 3), in their
 * parent joints': a point p riding on the section at s of a bent link moves to
 * p + jRb (u + (R - I) v), v = jRb^T p - s e the offset from the section in the beam
 * frame, R = exp(w) by Rodrigues: (R - I) v = A w x v + B w x (w x v), A = sin t / t,
 * B = (1 - cos t) / t^2 (their series below t = 1e-8 rad). */
static void carry(const Riding *r, Py_ssize_t i, double *rod, double *base) {
    const Py_ssize_t m = r->m;
    memcpy(rod, r->fixed, 3 * m * sizeof(double));
    memcpy(base, r->fixed + 3 * m, 3 * m * sizeof(double));
    for (Py_ssize_t a = 0; a < r->count; a++) {
        const long long *s = r->slots + 4 * a;
        const Buf *lb = r->bufs + 3 * s[0];
        const Py_ssize_t site = s[1];
        const double x = at3(&lb[0], i, site, 0);
        const double u[3] = {at3(&lb[1], i, site, 0), at3(&lb[1], i, site, 1),
                             at3(&lb[1], i, site, 2)};
        const double w[3] = {at3(&lb[2], i, site, 0), at3(&lb[2], i, site, 1),
                             at3(&lb[2], i, site, 2)};
        const double *g = r->geometry + 15 * a, *jp = g + 3, *jRb = g + 6;
        const double v[3] = {g[0] - x, g[1], g[2]};
        const double t2 = dot3(w, w);
        double A, B;
        rodrigues_terms(t2, &A, &B);
        double wv[3], wwv[3], moved[3];
        cross3(w, v, wv);
        cross3(w, wv, wwv);
        for (int j = 0; j < 3; j++) moved[j] = (u[j] + A * wv[j]) + B * wwv[j];
        double *out = (s[3] ? rod : base) + 3 * s[2];
        for (int j = 0; j < 3; j++)
            out[j] = ((jp[j] + jRb[3 * j] * moved[0]) + jRb[3 * j + 1] * moved[1]) +
                     jRb[3 * j + 2] * moved[2];
    }
}

/* points(responses, slots, geometry, fixed, rod, base)
 *
 * The cylinders' attachments carried by the sections they ride on: rod, base (n, m, 3),
 * written (see carry()). */
static PyObject *points(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 6) {
        PyErr_SetString(PyExc_TypeError, "points takes 6 arguments");
        return NULL;
    }
    Buf b[5];
    memset(b, 0, sizeof b);
    Riding r;
    memset(&r, 0, sizeof r);
    PyObject *result = NULL;
    if (take(args[4], &b[3], 0, 1, -1, "rod") < 0) goto done;
    const Py_ssize_t n = leading(&b[3], 3, "rod");
    if (n < 0) goto done;
    const Py_ssize_t m = b[3].view.shape[1];
    if (take(args[5], &b[4], 0, 1, n * m * 3, "base") < 0 ||
        take_riding(args[0], args[1], args[2], args[3], n, m, b, &r) < 0)
        goto done;
    double *rod = D(b[3]), *base = D(b[4]);
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < n; i++) carry(&r, i, rod + 3 * m * i, base + 3 * m * i);
    Py_END_ALLOW_THREADS
    Py_INCREF(Py_None);
    result = Py_None;
done:
    drop_riding(&r);
    release(b, 5);
    return result;
}

/* -- the turns ---------------------------------------------------------------------- */

/* turns(responses, slots, geometry, fixed, liMi, joints, sections, axes, force, length,
 *       dead, stiffness, torque, k, theta, lost, compliant)
 *
 * Every giving joint's turn. liMi (n, nj, 4, 4); joints (m,) the driven joints; sections
 * a sequence of m: None, or the (n, 4, 4) transforms of the section the driven joint
 * rides on; axes (m, 3); force, length (n, m) and dead (n, m) bool the drives' forces;
 * stiffness (m,) [N/m]; torque (n, mc), k (mc,) the compliant joints'. Written: theta
 * (m, n) the cylinders' turns and lost (m, n) bool where they are out of reach, and
 * compliant (mc, n) = -torque / k.
 *
 * The driven joint's frame on the bent parent link is place = section liMi; the rod end
 * B turned by t about a is along + cos t normal + sin t side (Rodrigues, placed), and
 * with fixed = along + p - A the chord's length squared is C + P cos t + Q sin t, C =
 * |fixed|^2 + |normal|^2, P = 2 fixed.normal, Q = 2 fixed.side. The required length is
 * length - force / stiffness; of the two roots phi -+ alpha, phi = atan2(Q, P), alpha =
 * acos((required^2 - C) / hypot(P, Q)), the one near t = 0. Out of reach (NaN with all
 * finite) or at dead centre: a placeholder zero. */
static PyObject *turns(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 17) {
        PyErr_SetString(PyExc_TypeError, "turns takes 17 arguments");
        return NULL;
    }
    enum { NB = 16 };
    Buf b[NB];
    memset(b, 0, sizeof b);
    Riding r;
    memset(&r, 0, sizeof r);
    Buf *sb = NULL;
    Py_ssize_t taken_sections = 0;
    PyObject *seq = NULL, *result = NULL;
    if (take(args[4], &b[3], 0, 0, -1, "liMi") < 0 || take(args[5], &b[4], 1, 0, -1, "joints") < 0)
        goto done;
    const Py_ssize_t n = leading(&b[3], 4, "liMi"), m = ITEMS(b[4]);
    if (n < 0) goto done;
    const Py_ssize_t nj = b[3].view.shape[1];
    if (take(args[7], &b[5], 0, 0, 3 * m, "axes") < 0 ||
        take(args[8], &b[6], 0, 0, n * m, "force") < 0 ||
        take(args[9], &b[7], 0, 0, n * m, "length") < 0 ||
        take_flags(args[10], &b[8], 0, n * m, "dead") < 0 ||
        take(args[11], &b[9], 0, 0, m, "stiffness") < 0 ||
        take(args[13], &b[11], 0, 0, -1, "k") < 0)
        goto done;
    const Py_ssize_t mc = ITEMS(b[11]);
    if (take(args[12], &b[10], 0, 0, n * mc, "torque") < 0 ||
        take(args[14], &b[12], 0, 1, m * n, "theta") < 0 ||
        take_flags(args[15], &b[13], 1, m * n, "lost") < 0 ||
        take(args[16], &b[14], 0, 1, mc * n, "compliant") < 0 ||
        take_riding(args[0], args[1], args[2], args[3], n, m, b, &r) < 0)
        goto done;
    const long long *joints = L(b[4]);
    for (Py_ssize_t c = 0; c < m; c++)
        if (joints[c] < 1 || joints[c] >= nj) {
            PyErr_SetString(PyExc_ValueError, "joints: out of range");
            goto done;
        }
    seq = PySequence_Fast(args[6], "sections: expected a sequence");
    if (!seq) goto done;
    if (PySequence_Fast_GET_SIZE(seq) != m) {
        PyErr_SetString(PyExc_ValueError, "sections: expected one per cylinder");
        goto done;
    }
    sb = PyMem_Calloc((size_t)(m ? m : 1), sizeof(Buf));
    if (!sb) {
        PyErr_NoMemory();
        goto done;
    }
    for (; taken_sections < m; taken_sections++) {
        PyObject *item = PySequence_Fast_GET_ITEM(seq, taken_sections);
        if (item == Py_None) continue;
        Buf *t = &sb[taken_sections];
        if (take_strided(item, t, 3, NULL, "sections") < 0) {
            taken_sections++;
            goto done;
        }
        if (t->view.shape[0] != n || t->view.shape[1] != 4 || t->view.shape[2] != 4) {
            PyErr_SetString(PyExc_ValueError, "sections: expected (n, 4, 4) transforms");
            taken_sections++;
            goto done;
        }
    }
    double *rod = PyMem_Malloc(6 * (size_t)(m ? m : 1) * sizeof(double));
    if (!rod) {
        PyErr_NoMemory();
        goto done;
    }
    double *base = rod + 3 * m;
    const double *liMi = D(b[3]), *axes = D(b[5]), *force = D(b[6]), *length = D(b[7]);
    const double *stiffness = D(b[9]), *torque = D(b[10]), *kc = D(b[11]);
    const unsigned char *dead = (const unsigned char *)b[8].view.buf;
    double *theta = D(b[12]), *compliant = D(b[14]);
    unsigned char *lost = (unsigned char *)b[13].view.buf;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < n; i++) {
        for (Py_ssize_t c = 0; c < mc; c++) compliant[c * n + i] = -torque[i * mc + c] / kc[c];
        carry(&r, i, rod, base);
        for (Py_ssize_t c = 0; c < m; c++) {
            const double *li = liMi + (i * nj + joints[c]) * 16, *a = axes + 3 * c;
            double place[16];
            if (sb[c].held) {
                double section[16];
                for (int e = 0; e < 16; e++) section[e] = at3(&sb[c], i, e / 4, e % 4);
                compose44(section, li, place);
            } else
                memcpy(place, li, sizeof place);
            const double *B = rod + 3 * c, *A = base + 3 * c;
            const double ab = dot3(B, a);
            double along[3], off[3], turned[3], normal[3], side[3], fixed[3];
            for (int j = 0; j < 3; j++) {
                along[j] = ab * a[j];
                off[j] = B[j] - along[j];
            }
            cross3(a, B, turned);
            rotate(place, off, normal);
            rotate(place, turned, side);
            rotate(place, along, fixed);
            for (int j = 0; j < 3; j++) fixed[j] = (fixed[j] + place[4 * j + 3]) - A[j];
            const double C = dot3(fixed, fixed) + dot3(normal, normal);
            const double P = 2.0 * dot3(fixed, normal), Q = 2.0 * dot3(fixed, side);
            const double required = length[i * m + c] - force[i * m + c] / stiffness[c];
            const double phi = atan2(Q, P);
            const double alpha = acos((required * required - C) / hypot(P, Q));
            double t = phi - (phi >= 0.0 ? alpha : -alpha);
            const int out = isnan(t) && isfinite(C) && isfinite(required);
            if (out || dead[i * m + c]) t = 0.0;
            theta[c * n + i] = t;
            lost[c * n + i] = (unsigned char)out;
        }
    }
    Py_END_ALLOW_THREADS
    PyMem_Free(rod);
    Py_INCREF(Py_None);
    result = Py_None;
done:
    if (sb) release(sb, (int)taken_sections);
    PyMem_Free(sb);
    Py_XDECREF(seq);
    drop_riding(&r);
    release(b, NB);
    return result;
}

/* -- the forces on the deflected chain ---------------------------------------------- */

/* bent(wrench, axes, joints, compliant, subspaces, dead, responses, slots, geometry,
 *      fixed, oD, parents, liMi, direction, rod, length, force, lever, held, torque,
 *      dead_flags)
 *
 * The drives' forces on a deflected chain (second order): each cylinder from its base
 * on the bent parent link to its rod end on the bent child (carry()), its base brought
 * into the driven joint i's frame through its parent joint p's, oD (n, nj, 4, 4) the
 * deflected joints: rel = oD_i^-1 oD_p, R = R_i^T R_p, t = R_i^T (t_p - t_i); d = (B -
 * (R A + t)) / |...|. parents (m,) the joints p; the length the dead-centre test scales
 * by is the rigid one (liMi). Written: direction, rod (n, m, 3), length (n, m) and the
 * forces as forces(). */
static PyObject *bent(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 21) {
        PyErr_SetString(PyExc_TypeError, "bent takes 21 arguments");
        return NULL;
    }
    enum { NB = 19 };
    Buf b[NB];
    memset(b, 0, sizeof b);
    Riding r;
    memset(&r, 0, sizeof r);
    PyObject *result = NULL;
    Drives k = {.n = -1};
    if (take(args[12], &b[8], 0, 0, -1, "liMi") < 0) goto done;
    k.n = leading(&b[8], 4, "liMi");
    if (k.n < 0 || take_drives(args, b, &k) < 0) goto done;
    const Py_ssize_t n = k.n, m = k.m, nj = k.nj;
    if (b[8].view.shape[1] != nj) {
        PyErr_SetString(PyExc_ValueError, "liMi: another number of joints than the wrenches");
        goto done;
    }
    if (take(args[10], &b[9], 0, 0, n * nj * 16, "oD") < 0 ||
        take(args[11], &b[10], 1, 0, m, "parents") < 0 ||
        take(args[13], &b[11], 0, 1, n * m * 3, "direction") < 0 ||
        take(args[14], &b[12], 0, 1, n * m * 3, "rod") < 0 ||
        take(args[15], &b[13], 0, 1, n * m, "length") < 0 ||
        take_outputs(args + 16, b + 14, &k) < 0 ||
        take_riding(args[6], args[7], args[8], args[9], n, m, b + 5, &r) < 0)
        goto done;
    const long long *parents = L(b[10]);
    for (Py_ssize_t c = 0; c < m; c++)
        if (parents[c] < 0 || parents[c] >= nj) {
            PyErr_SetString(PyExc_ValueError, "parents: out of range");
            goto done;
        }
    double *bases = PyMem_Malloc(3 * (size_t)(m ? m : 1) * sizeof(double));
    if (!bases) {
        PyErr_NoMemory();
        goto done;
    }
    const double *liMi = D(b[8]), *oD = D(b[9]);
    double *direction = D(b[11]), *rod = D(b[12]), *length = D(b[13]);
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < n; i++) {
        double *di = direction + 3 * m * i, *ri = rod + 3 * m * i, *li = length + m * i;
        carry(&r, i, ri, bases);
        for (Py_ssize_t c = 0; c < m; c++) {
            double unused[3];
            rigid_cylinder(liMi + (i * nj + k.joints[c]) * 16, r.fixed + 3 * c,
                           r.fixed + 3 * (m + c), unused, li + c);
            const double *Mi = oD + (i * nj + k.joints[c]) * 16;
            const double *Mp = oD + (i * nj + parents[c]) * 16;
            double rel[16], gap[3], local[3], chord[3];
            for (int row = 0; row < 3; row++) {
                for (int col = 0; col < 3; col++)
                    rel[4 * row + col] = (Mi[row] * Mp[col] + Mi[4 + row] * Mp[4 + col]) +
                                         Mi[8 + row] * Mp[8 + col];
                gap[row] = Mp[4 * row + 3] - Mi[4 * row + 3];
            }
            rotate_back(Mi, gap, local);
            for (int row = 0; row < 3; row++) rel[4 * row + 3] = local[row];
            rotate(rel, bases + 3 * c, local);
            for (int j = 0; j < 3; j++) chord[j] = ri[3 * c + j] - (local[j] + rel[4 * j + 3]);
            const double size = sqrt(dot3(chord, chord));
            for (int j = 0; j < 3; j++) di[3 * c + j] = chord[j] / size;
        }
        forces_at(&k, i, di, ri, li, b + 14);
    }
    Py_END_ALLOW_THREADS
    PyMem_Free(bases);
    Py_INCREF(Py_None);
    result = Py_None;
done:
    drop_riding(&r);
    release(b, NB);
    return result;
}

/* -- the report --------------------------------------------------------------------- */

/* Why a cylinder cannot hold its pose: 0 held, 1 at dead centre, 2 out of its reach
 * (boomkit.drives HELD, DEAD_CENTRE, OUT_OF_REACH): the report's codes and unheld's. */
static inline signed char refusal_code(int dead, int out) { return dead ? 1 : (out ? 2 : 0); }

/* report(force, length, dead, stiffness, turn, lost, torque, k, cylinder_column,
 *        compliant_column, deflected, stroke, turns, codes)
 *
 * force, length (n, m), dead (n, m) bool, stiffness (m,); turn a sequence of m (n,)
 * arrays (the cylinders' turns), lost a sequence of m (n,) bool arrays or None (none
 * lost); torque (n, mc), k (mc,); the columns (m,), (mc,) of the joints in q. Written:
 * deflected = length + stroke, stroke = -force / stiffness (n, m); turns (n, nv), zero
 * but where a joint gives; codes (n, m) int8: 0 held, 1 dead centre, 2 out of reach. */
static PyObject *report(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 14) {
        PyErr_SetString(PyExc_TypeError, "report takes 14 arguments");
        return NULL;
    }
    enum { NB = 12 };
    Buf b[NB];
    memset(b, 0, sizeof b);
    Buf *tb = NULL;
    Py_ssize_t taken = 0;
    PyObject *tseq = NULL, *lseq = NULL, *result = NULL;
    if (take(args[3], &b[3], 0, 0, -1, "stiffness") < 0 || take(args[7], &b[5], 0, 0, -1, "k") < 0 ||
        take(args[12], &b[10], 0, 1, -1, "turns") < 0)
        goto done;
    const Py_ssize_t m = ITEMS(b[3]), mc = ITEMS(b[5]);
    const Py_ssize_t n = leading(&b[10], 2, "turns");
    if (n < 0) goto done;
    const Py_ssize_t nv = b[10].view.shape[1];
    if (take(args[0], &b[0], 0, 0, n * m, "force") < 0 ||
        take(args[1], &b[1], 0, 0, n * m, "length") < 0 ||
        take_flags(args[2], &b[2], 0, n * m, "dead") < 0 ||
        take(args[6], &b[4], 0, 0, n * mc, "torque") < 0 ||
        take(args[8], &b[6], 1, 0, m, "cylinder_column") < 0 ||
        take(args[9], &b[7], 1, 0, mc, "compliant_column") < 0 ||
        take(args[10], &b[8], 0, 1, n * m, "deflected") < 0 ||
        take(args[11], &b[9], 0, 1, n * m, "stroke") < 0 ||
        take_flags(args[13], &b[11], 1, n * m, "codes") < 0)
        goto done;
    const long long *ccol = L(b[6]), *kcol = L(b[7]);
    for (Py_ssize_t c = 0; c < m; c++)
        if (ccol[c] < 0 || ccol[c] >= nv) {
            PyErr_SetString(PyExc_ValueError, "cylinder_column: out of range");
            goto done;
        }
    for (Py_ssize_t c = 0; c < mc; c++)
        if (kcol[c] < 0 || kcol[c] >= nv) {
            PyErr_SetString(PyExc_ValueError, "compliant_column: out of range");
            goto done;
        }
    tseq = PySequence_Fast(args[4], "turn: expected a sequence");
    lseq = tseq ? PySequence_Fast(args[5], "lost: expected a sequence") : NULL;
    if (!lseq) goto done;
    if (PySequence_Fast_GET_SIZE(tseq) != m || PySequence_Fast_GET_SIZE(lseq) != m) {
        PyErr_SetString(PyExc_ValueError, "turn, lost: expected one per cylinder");
        goto done;
    }
    tb = PyMem_Calloc(2 * (size_t)(m ? m : 1), sizeof(Buf));
    if (!tb) {
        PyErr_NoMemory();
        goto done;
    }
    for (; taken < m; taken++) {
        PyObject *lost = PySequence_Fast_GET_ITEM(lseq, taken);
        if (take(PySequence_Fast_GET_ITEM(tseq, taken), &tb[2 * taken], 0, 0, n, "turn") < 0 ||
            (lost != Py_None && take_flags(lost, &tb[2 * taken + 1], 0, n, "lost") < 0)) {
            taken++;
            goto done;
        }
    }
    const double *force = D(b[0]), *length = D(b[1]), *stiffness = D(b[3]), *torque = D(b[4]);
    const double *kc = D(b[5]);
    const unsigned char *dead = (const unsigned char *)b[2].view.buf;
    double *deflected = D(b[8]), *stroke = D(b[9]), *turns = D(b[10]);
    signed char *codes = (signed char *)b[11].view.buf;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < n; i++) {
        double *ti = turns + i * nv;
        memset(ti, 0, (size_t)nv * sizeof(double));
        for (Py_ssize_t c = 0; c < mc; c++) ti[kcol[c]] = -torque[i * mc + c] / kc[c];
        for (Py_ssize_t c = 0; c < m; c++) {
            const Py_ssize_t at = i * m + c;
            const double s = -force[at] / stiffness[c];
            stroke[at] = s;
            deflected[at] = length[at] + s;
            ti[ccol[c]] = D(tb[2 * c])[i];
            const int out = tb[2 * c + 1].held && ((const unsigned char *)tb[2 * c + 1].view.buf)[i];
            codes[at] = refusal_code(dead[at], out);
        }
    }
    Py_END_ALLOW_THREADS
    Py_INCREF(Py_None);
    result = Py_None;
done:
    if (tb) release(tb, (int)(2 * taken));
    PyMem_Free(tb);
    Py_XDECREF(tseq);
    Py_XDECREF(lseq);
    release(b, NB);
    return result;
}

/* unheld(dead, lost, out): dead (n, m) bool, lost a sequence of m (n,) bool arrays or
 * None (as report's); written out (n,) bool: the poses a cylinder cannot hold (a code
 * of report's that is not 0), without the rest of the report. */
static PyObject *unheld(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 3) {
        PyErr_SetString(PyExc_TypeError, "unheld takes 3 arguments");
        return NULL;
    }
    Buf b[2];
    memset(b, 0, sizeof b);
    Buf *lb = NULL;
    Py_ssize_t taken = 0;
    PyObject *lseq = NULL, *result = NULL;
    if (take_flags(args[2], &b[1], 1, -1, "out") < 0) goto done;
    const Py_ssize_t n = b[1].view.len;
    if (take_flags(args[0], &b[0], 0, -1, "dead") < 0) goto done;
    const Py_ssize_t m = n ? b[0].view.len / n : 0;
    if (m * n != b[0].view.len) {
        PyErr_SetString(PyExc_ValueError, "dead: expected (n, m) flags");
        goto done;
    }
    lseq = PySequence_Fast(args[1], "lost: expected a sequence");
    if (!lseq) goto done;
    if (n && PySequence_Fast_GET_SIZE(lseq) != m) {
        PyErr_SetString(PyExc_ValueError, "lost: expected one per cylinder");
        goto done;
    }
    const Py_ssize_t ml = PySequence_Fast_GET_SIZE(lseq);
    lb = PyMem_Calloc((size_t)(ml ? ml : 1), sizeof(Buf));
    if (!lb) {
        PyErr_NoMemory();
        goto done;
    }
    for (; taken < ml; taken++) {
        PyObject *lost = PySequence_Fast_GET_ITEM(lseq, taken);
        if (lost != Py_None && take_flags(lost, &lb[taken], 0, n, "lost") < 0) {
            taken++;
            goto done;
        }
    }
    {
        const unsigned char *dead = (const unsigned char *)b[0].view.buf;
        unsigned char *o = (unsigned char *)b[1].view.buf;
        for (Py_ssize_t i = 0; i < n; i++) {
            int any = 0;
            for (Py_ssize_t c = 0; c < m; c++) {
                const int out = lb[c].held && ((const unsigned char *)lb[c].view.buf)[i];
                any |= refusal_code(dead[i * m + c], out) != 0;
            }
            o[i] = (unsigned char)any;
        }
    }
    Py_INCREF(Py_None);
    result = Py_None;
done:
    if (lb) release(lb, (int)taken);
    PyMem_Free(lb);
    Py_XDECREF(lseq);
    release(b, 2);
    return result;
}

/* -- module ------------------------------------------------------------------------- */

static PyMethodDef methods[] = {
    {"unheld", (PyCFunction)(void (*)(void))unheld, METH_FASTCALL,
     "unheld(dead, lost, out): the poses a cylinder cannot hold (report's codes not 0)."},
    {"cylinders", (PyCFunction)(void (*)(void))cylinders, METH_FASTCALL,
     "cylinders(liMi, joints, fixed, direction, length): the rigid cylinders."},
    {"forces", (PyCFunction)(void (*)(void))forces, METH_FASTCALL,
     "forces(wrench, axes, joints, compliant, subspaces, dead, direction, rod, length, force, "
     "lever, held, torque, dead_flags): the drives' forces from given cylinder geometry."},
    {"rigid", (PyCFunction)(void (*)(void))rigid, METH_FASTCALL,
     "rigid(wrench, axes, joints, compliant, subspaces, dead, liMi, fixed, direction, rod, "
     "length, force, lever, held, torque, dead_flags): the drives' forces on the rigid boom."},
    {"points", (PyCFunction)(void (*)(void))points, METH_FASTCALL,
     "points(responses, slots, geometry, fixed, rod, base): the attachments on the bent links."},
    {"turns", (PyCFunction)(void (*)(void))turns, METH_FASTCALL,
     "turns(responses, slots, geometry, fixed, liMi, joints, sections, axes, force, length, "
     "dead, stiffness, torque, k, theta, lost, compliant): the giving joints' turns."},
    {"bent", (PyCFunction)(void (*)(void))bent, METH_FASTCALL,
     "bent(wrench, axes, joints, compliant, subspaces, dead, responses, slots, geometry, fixed, "
     "oD, parents, liMi, direction, rod, length, force, lever, held, torque, dead_flags): the "
     "drives' forces on a deflected chain."},
    {"report", (PyCFunction)(void (*)(void))report, METH_FASTCALL,
     "report(force, length, dead, stiffness, turn, lost, torque, k, cylinder_column, "
     "compliant_column, deflected, stroke, turns, codes): what is reported of the drives."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "boomkit._drives",
    "The joints' drives' compiled kernels (see boomkit/_drives.c).", -1,
    methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__drives(void) { return boomkit_module(&module); }
