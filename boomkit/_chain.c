/* The deflected chain of boomkit's engine, for n poses at once (boomkit.deflection.Engine
 * works out what rides where, once per engine, and calls these).
 *
 * sections: the rigid motion of the section every joint and frame rides on;
 * chain: the joints composed through those sections and turned where their drives give,
 *        and the frames;
 * bent: each joint's deflected placement in its parent's;
 * jacobian: the endpoint Jacobian of a chain of joint placements;
 * turn_joint: one joint's turn, the step chain applies after composing it.
 *
 * The responses, placements and turns come from the rest of the engine as numpy views
 * (slices of larger arrays), so they are read through their strides; the plan arrays and
 * the outputs are C-contiguous (see _kernels.h).
 */
#include "_kernels.h"

/* -- strided views ------------------------------------------------------------------ */

/* The item at byte offset off of a view. */
#define AT(v, off) (*(const double *)((const char *)(v).view.buf + (off)))
#define ST(v, d) ((v).view.strides[d])

/* Placement [a, b] of an (A, B, 4, 4) view, into m (16, row-major). */
static inline void load44(const Buf *v, Py_ssize_t a, Py_ssize_t b, double *m) {
    const Py_ssize_t base = a * ST(*v, 0) + b * ST(*v, 1);
    for (int r = 0; r < 4; r++)
        for (int c = 0; c < 4; c++) m[4 * r + c] = AT(*v, base + r * ST(*v, 2) + c * ST(*v, 3));
}

/* -- sums every kernel below writes out once ---------------------------------------- */

/* Turn the placement p (4 x 4) by t along its joint's motion, subspace s (linear,
 * angular; a unit axis in one half). Prismatic: the origin moves by t R s_lin. Revolute
 * about a frame axis +-e_e (the usual joint): the other two columns of R mix, cos t and
 * +-sin t. About any other axis a: R (I + sin t K + (1 - cos t) K^2), K = [a]x. */
static inline void turn_into(double *p, const double *s, double t) {
    const double *a = s + 3;
    if (a[0] == 0.0 && a[1] == 0.0 && a[2] == 0.0) {
        for (int r = 0; r < 3; r++) {
            const double along = (p[4 * r] * s[0] + p[4 * r + 1] * s[1]) + p[4 * r + 2] * s[2];
            p[4 * r + 3] += along * t;
        }
        return;
    }
    int e = -1;
    for (int d = 0; d < 3 && e < 0; d++)
        if (fabs(a[d]) == 1.0) e = d;
    if (e >= 0) {
        const int i = (e + 1) % 3, j = (e + 2) % 3;
        const double c = cos(t), sn = sin(t) * a[e];
        for (int r = 0; r < 3; r++) {
            const double ci = p[4 * r + i], cj = p[4 * r + j];
            p[4 * r + i] = c * ci + sn * cj;
            p[4 * r + j] = c * cj - sn * ci;
        }
        return;
    }
    const double K[9] = {0, -a[2], a[1], a[2], 0, -a[0], -a[1], a[0], 0};
    double K2[9];
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            K2[3 * r + c] = (K[3 * r] * K[c] + K[3 * r + 1] * K[3 + c]) + K[3 * r + 2] * K[6 + c];
    const double sn = sin(t), c1 = 1.0 - cos(t);
    for (int r = 0; r < 3; r++) {
        const double R0 = p[4 * r], R1 = p[4 * r + 1], R2 = p[4 * r + 2];
        for (int c = 0; c < 3; c++) {
            const double rk = (R0 * K[c] + R1 * K[3 + c]) + R2 * K[6 + c];
            const double rk2 = (R0 * K2[c] + R1 * K2[3 + c]) + R2 * K2[6 + c];
            p[4 * r + c] = (p[4 * r + c] + sn * rk) + c1 * rk2;
        }
    }
}

/* Take a sequence of objects (a list or tuple), a new reference or NULL. */
static PyObject *sequence(PyObject *obj, const char *name) {
    if (!PyList_Check(obj) && !PyTuple_Check(obj)) {
        PyErr_Format(PyExc_TypeError, "%s: expected a list or tuple", name);
        return NULL;
    }
    return PySequence_Fast(obj, name);
}

/* -- section transforms ------------------------------------------------------------- */

/* sections(responses, link, site, jRb, axis, out)
 *
 * responses: every link's (x (n, s), disp (n, s, 3), rot (n, s, 3)), its sections'
 * positions [m], displacements [m] and rotation vectors [rad] in its beam frame (a
 * Response, or any sequence of the three); link, site (m,) int64: the link and the
 * section of every transform; jRb (m, 3, 3): the beam frame of its link in the joint's;
 * axis (m, 3): its link's span axis e in the joint frame; out (m, n, 4, 4), written
 * (transform by transform: each one's poses contiguous).
 * With u = jRb u_b, r = jRb r_b, R = exp(r): a point p of the section at x moves to
 * R (p - x e) + x e + u, the placement (R, x (e - R e) + u). */
static PyObject *sections(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 6) {
        PyErr_SetString(PyExc_TypeError, "sections takes 6 arguments");
        return NULL;
    }
    Buf b[6];
    memset(b, 0, sizeof b);
    Buf *views = NULL;
    PyObject *links = NULL, *result = NULL;
    Py_ssize_t nl = 0;
    if (take(args[1], &b[1], 1, 0, -1, "link") < 0) goto done;
    const Py_ssize_t m = ITEMS(b[1]);
    if (take(args[2], &b[2], 1, 0, m, "site") < 0 ||
        take(args[3], &b[3], 0, 0, 9 * m, "jRb") < 0 ||
        take(args[4], &b[4], 0, 0, 3 * m, "axis") < 0 ||
        take(args[5], &b[5], 0, 1, -1, "out") < 0)
        goto done;
    const Py_ssize_t n = m ? ITEMS(b[5]) / (16 * m) : 0;
    if (m && n * 16 * m != ITEMS(b[5])) {
        PyErr_SetString(PyExc_ValueError, "out: expected (transforms, n, 4, 4)");
        goto done;
    }
    if (!(links = sequence(args[0], "responses"))) goto done;
    nl = PySequence_Fast_GET_SIZE(links);
    views = PyMem_Calloc(3 * (nl > 0 ? nl : 1), sizeof(Buf));
    if (!views) {
        PyErr_NoMemory();
        goto done;
    }
    const long long *link = L(b[1]), *site = L(b[2]);
    for (Py_ssize_t i = 0; i < m; i++) {
        const long long k = link[i];
        if (k < 0 || k >= nl) {
            PyErr_SetString(PyExc_ValueError, "link out of range of the responses");
            goto done;
        }
        if (views[3 * k].held) continue;
        PyObject *three = sequence(PySequence_Fast_GET_ITEM(links, k), "responses[k]");
        if (!three) goto done;
        if (PySequence_Fast_GET_SIZE(three) != 3) {
            Py_DECREF(three);
            PyErr_SetString(PyExc_ValueError, "responses[k]: expected (x, disp, rot)");
            goto done;
        }
        const Py_ssize_t xs[2] = {n, -1};
        int bad = take_strided(PySequence_Fast_GET_ITEM(three, 0), &views[3 * k], 2, xs, "x");
        if (!bad) {
            const Py_ssize_t s3[3] = {n, views[3 * k].view.shape[1], 3};
            bad = take_strided(PySequence_Fast_GET_ITEM(three, 1), &views[3 * k + 1], 3, s3,
                            "disp") < 0 ||
                  take_strided(PySequence_Fast_GET_ITEM(three, 2), &views[3 * k + 2], 3, s3,
                            "rot") < 0;
        }
        Py_DECREF(three);
        if (bad) goto done;
    }
    for (Py_ssize_t i = 0; i < m; i++)
        if (site[i] < 0 || site[i] >= views[3 * link[i]].view.shape[1]) {
            PyErr_SetString(PyExc_ValueError, "site out of range of its link's sections");
            goto done;
        }
    const double *jRb = D(b[3]), *axis = D(b[4]);
    double *out = D(b[5]);
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t k = 0; k < n; k++)
        for (Py_ssize_t i = 0; i < m; i++) {
            const Buf *xv = &views[3 * link[i]], *dv = xv + 1, *rv = xv + 2;
            const Py_ssize_t s = site[i];
            const double x = AT(*xv, k * ST(*xv, 0) + s * ST(*xv, 1));
            double ub[3], rb[3], u[3], r[3];
            for (int c = 0; c < 3; c++) {
                ub[c] = AT(*dv, k * ST(*dv, 0) + s * ST(*dv, 1) + c * ST(*dv, 2));
                rb[c] = AT(*rv, k * ST(*rv, 0) + s * ST(*rv, 1) + c * ST(*rv, 2));
            }
            rotate3(jRb + 9 * i, ub, u);
            rotate3(jRb + 9 * i, rb, r);
            double *p = out + 16 * (i * n + k);
            exp3_into(r, p, 4);
            const double *e = axis + 3 * i;
            for (int row = 0; row < 3; row++) {
                const double *R = p + 4 * row;
                const double turned = (R[0] * e[0] + R[1] * e[1]) + R[2] * e[2];
                p[4 * row + 3] = x * (e[row] - turned) + u[row];
            }
            p[12] = p[13] = p[14] = 0.0;
            p[15] = 1.0;
        }
    Py_END_ALLOW_THREADS
    Py_INCREF(Py_None);
    result = Py_None;
done:
    if (views) release(views, 3 * nl);
    PyMem_Free(views);
    Py_XDECREF(links);
    release(b, 6);
    return result;
}

/* -- the chain ---------------------------------------------------------------------- */

/* chain(liMi, oMi, placed, parents, joint_at, turn_of, turns, subspace, frame_joints,
 *       frame_placements, frame_at, oD, oMf_r, oMf_d)
 *
 * liMi, oMi (n, nj, 4, 4): the rigid joint placements in their parents' and the base's;
 * placed (m, n, 4, 4): the section transforms (sections); parents, joint_at, turn_of
 * (nj,) int64: each joint's parent, the transform it rides on (-1: none) and its column
 * in turns (-1: it does not turn); turns: the joints' turns [rad] or [m], an
 * (n, g) array or a sequence of g (n,) arrays, or None (no turns); subspace (nj, 6) the
 * joints' motion subspaces; frame_joints (f,) int64, frame_placements (f, 4, 4) and
 * frame_at (f,) int64: the frames wanted, their joints, placements and the transforms
 * they ride on (-1: none). Written: oD (n, nj, 4, 4) the deflected joint placements,
 * oD[i] = oD[parent] section liMi[i] turn_i (where nothing bends or turns above a joint,
 * the products of its rigid placement in oMi, bit for bit: compose44's, as
 * _kernels.c's placements), and oMf_r, oMf_d (n, f, 4, 4) the rigid and deflected frame
 * placements, oMi[joint] placement and oD[joint] section placement. */
static PyObject *chain(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 14) {
        PyErr_SetString(PyExc_TypeError, "chain takes 14 arguments");
        return NULL;
    }
    enum { NB = 10 };
    Buf b[NB]; /* parents, joint_at, turn_of, subspace, frame_joints, frame_placements,
                  frame_at, oD, oMf_r, oMf_d */
    memset(b, 0, sizeof b);
    Buf v[3]; /* liMi, oMi, placed */
    memset(v, 0, sizeof v);
    Buf *tv = NULL;
    Py_ssize_t g = 0, ntv = 0;
    int columns = 0; /* turns is one (n, g) array */
    PyObject *seq = NULL, *result = NULL;
    if (take(args[3], &b[0], 1, 0, -1, "parents") < 0) goto done;
    const Py_ssize_t nj = ITEMS(b[0]);
    if (take(args[4], &b[1], 1, 0, nj, "joint_at") < 0 ||
        take(args[5], &b[2], 1, 0, nj, "turn_of") < 0 ||
        take(args[7], &b[3], 0, 0, 6 * nj, "subspace") < 0 ||
        take(args[8], &b[4], 1, 0, -1, "frame_joints") < 0)
        goto done;
    const Py_ssize_t nf = ITEMS(b[4]);
    if (take(args[9], &b[5], 0, 0, 16 * nf, "frame_placements") < 0 ||
        take(args[10], &b[6], 1, 0, nf, "frame_at") < 0)
        goto done;
    const Py_ssize_t s4[4] = {-1, nj, 4, 4};
    if (take_strided(args[0], &v[0], 4, s4, "liMi") < 0) goto done;
    const Py_ssize_t n = v[0].view.shape[0];
    const Py_ssize_t s4n[4] = {n, nj, 4, 4}, sp[4] = {-1, n, 4, 4};
    if (take_strided(args[1], &v[1], 4, s4n, "oMi") < 0 ||
        take_strided(args[2], &v[2], 4, sp, "placed") < 0 ||
        take(args[11], &b[7], 0, 1, n * nj * 16, "oD") < 0 ||
        take(args[12], &b[8], 0, 1, n * nf * 16, "oMf_r") < 0 ||
        take(args[13], &b[9], 0, 1, n * nf * 16, "oMf_d") < 0)
        goto done;
    const Py_ssize_t m = v[2].view.shape[0];
    /* The turns: g columns, each a strided (n,) view. */
    PyObject *turns = args[6];
    if (turns == Py_None) {
        g = 0;
    } else if (PyList_Check(turns) || PyTuple_Check(turns)) {
        if (!(seq = sequence(turns, "turns"))) goto done;
        g = PySequence_Fast_GET_SIZE(seq);
        ntv = g;
        tv = PyMem_Calloc(g > 0 ? g : 1, sizeof(Buf));
        if (!tv) {
            PyErr_NoMemory();
            goto done;
        }
        const Py_ssize_t s1[1] = {n};
        for (Py_ssize_t c = 0; c < g; c++)
            if (take_strided(PySequence_Fast_GET_ITEM(seq, c), &tv[c], 1, s1, "turns[j]") < 0)
                goto done;
    } else {
        ntv = 1;
        tv = PyMem_Calloc(1, sizeof(Buf));
        if (!tv) {
            PyErr_NoMemory();
            goto done;
        }
        const Py_ssize_t s2[2] = {n, -1};
        if (take_strided(turns, &tv[0], 2, s2, "turns") < 0) goto done;
        g = tv[0].view.shape[1];
        columns = 1;
    }
    const long long *parents = L(b[0]), *joint_at = L(b[1]), *turn_of = L(b[2]);
    const long long *frame_joints = L(b[4]), *frame_at = L(b[6]);
    for (Py_ssize_t i = 1; i < nj; i++)
        if (parents[i] < 0 || parents[i] >= i || joint_at[i] < -1 || joint_at[i] >= m ||
            turn_of[i] < -1 || turn_of[i] >= (turns == Py_None ? nj : g)) {
            PyErr_SetString(PyExc_ValueError, "parents, joint_at or turn_of out of range");
            goto done;
        }
    for (Py_ssize_t f = 0; f < nf; f++)
        if (frame_joints[f] < 0 || frame_joints[f] >= nj || frame_at[f] < -1 ||
            frame_at[f] >= m) {
            PyErr_SetString(PyExc_ValueError, "frame_joints or frame_at out of range");
            goto done;
        }
    const double *subspace = D(b[3]), *fp = D(b[5]);
    double *oD = D(b[7]), *oMf_r = D(b[8]), *oMf_d = D(b[9]);
    const int turning = turns != Py_None;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t k = 0; k < n; k++) {
        double *od = oD + k * nj * 16;
        memset(od, 0, 16 * sizeof(double));
        od[0] = od[5] = od[10] = od[15] = 1.0;
        double li[16], sec[16], tmp[16];
        for (Py_ssize_t i = 1; i < nj; i++) {
            double *oi = od + 16 * i;
            if (joint_at[i] < 0) {
                load44(&v[0], k, i, li);
                compose44(od + 16 * parents[i], li, oi);
            } else {
                load44(&v[0], k, i, li);
                load44(&v[2], joint_at[i], k, sec);
                compose44(od + 16 * parents[i], sec, tmp);
                compose44(tmp, li, oi);
            }
            if (turning && turn_of[i] >= 0) {
                const Py_ssize_t c = turn_of[i];
                const double t = columns ? AT(tv[0], k * ST(tv[0], 0) + c * ST(tv[0], 1))
                                         : AT(tv[c], k * ST(tv[c], 0));
                turn_into(oi, subspace + 6 * i, t);
            }
        }
        for (Py_ssize_t f = 0; f < nf; f++) {
            const long long j = frame_joints[f];
            double *fr = oMf_r + 16 * (k * nf + f), *fd = oMf_d + 16 * (k * nf + f);
            load44(&v[1], k, j, li);
            compose44(li, fp + 16 * f, fr);
            if (frame_at[f] < 0) {
                compose44(od + 16 * j, fp + 16 * f, fd);
            } else {
                load44(&v[2], frame_at[f], k, sec);
                compose44(od + 16 * j, sec, tmp);
                compose44(tmp, fp + 16 * f, fd);
            }
        }
    }
    Py_END_ALLOW_THREADS
    Py_INCREF(Py_None);
    result = Py_None;
done:
    if (tv) release(tv, ntv);
    PyMem_Free(tv);
    Py_XDECREF(seq);
    release(v, 3);
    release(b, NB);
    return result;
}

/* -- bent placements ---------------------------------------------------------------- */

/* bent(liMi, oD, parents, riding, giving, transforms, out)
 *
 * liMi, oD (n, nj, 4, 4): the rigid joint placements in their parents' and the deflected
 * ones in the base's; parents, riding, giving (nj,) int64: each joint's parent, the
 * entry of transforms (a sequence of (n, 4, 4) section transforms) it rides on (-1:
 * none), and 1 where it turns. Written: out (n, nj, 4, 4), each joint's deflected
 * placement in its parent's: section liMi[i] where it rides (liMi[i] else), and where
 * it turns the relative placement of the deflected chain, R_p^T R_i, R_p^T (t_i - t_p). */
static PyObject *bent(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 7) {
        PyErr_SetString(PyExc_TypeError, "bent takes 7 arguments");
        return NULL;
    }
    Buf b[4]; /* parents, riding, giving, out */
    memset(b, 0, sizeof b);
    Buf v[2]; /* liMi, oD */
    memset(v, 0, sizeof v);
    Buf *tv = NULL;
    Py_ssize_t g = 0;
    PyObject *seq = NULL, *result = NULL;
    if (take(args[2], &b[0], 1, 0, -1, "parents") < 0) goto done;
    const Py_ssize_t nj = ITEMS(b[0]);
    const Py_ssize_t s4[4] = {-1, nj, 4, 4};
    if (take(args[3], &b[1], 1, 0, nj, "riding") < 0 ||
        take(args[4], &b[2], 1, 0, nj, "giving") < 0 ||
        take_strided(args[0], &v[0], 4, s4, "liMi") < 0)
        goto done;
    const Py_ssize_t n = v[0].view.shape[0];
    const Py_ssize_t s4n[4] = {n, nj, 4, 4}, s3[3] = {n, 4, 4};
    if (take_strided(args[1], &v[1], 4, s4n, "oD") < 0 ||
        take(args[6], &b[3], 0, 1, n * nj * 16, "out") < 0 ||
        !(seq = sequence(args[5], "transforms")))
        goto done;
    g = PySequence_Fast_GET_SIZE(seq);
    tv = PyMem_Calloc(g > 0 ? g : 1, sizeof(Buf));
    if (!tv) {
        PyErr_NoMemory();
        goto done;
    }
    for (Py_ssize_t c = 0; c < g; c++)
        if (take_strided(PySequence_Fast_GET_ITEM(seq, c), &tv[c], 3, s3, "transforms[j]") < 0)
            goto done;
    const long long *parents = L(b[0]), *riding = L(b[1]), *giving = L(b[2]);
    for (Py_ssize_t i = 1; i < nj; i++)
        if (parents[i] < 0 || parents[i] >= i || riding[i] < -1 || riding[i] >= g) {
            PyErr_SetString(PyExc_ValueError, "parents or riding out of range");
            goto done;
        }
    double *out = D(b[3]);
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t k = 0; k < n; k++) {
        double li[16], sec[16], op[16], oi[16];
        for (Py_ssize_t i = 0; i < nj; i++) {
            double *o = out + 16 * (k * nj + i);
            load44(&v[0], k, i, li);
            if (i > 0 && riding[i] >= 0) {
                const Buf *t = &tv[riding[i]];
                for (int r = 0; r < 4; r++)
                    for (int c = 0; c < 4; c++)
                        sec[4 * r + c] = AT(*t, k * ST(*t, 0) + r * ST(*t, 1) + c * ST(*t, 2));
                compose44(sec, li, o);
            } else {
                memcpy(o, li, sizeof li);
            }
            if (i == 0 || !giving[i]) continue;
            load44(&v[1], k, parents[i], op);
            load44(&v[1], k, i, oi);
            const double d[3] = {oi[3] - op[3], oi[7] - op[7], oi[11] - op[11]};
            for (int r = 0; r < 3; r++) {
                for (int c = 0; c < 3; c++)
                    o[4 * r + c] = (op[r] * oi[c] + op[4 + r] * oi[4 + c]) + op[8 + r] * oi[8 + c];
                o[4 * r + 3] = (op[r] * d[0] + op[4 + r] * d[1]) + op[8 + r] * d[2];
            }
        }
    }
    Py_END_ALLOW_THREADS
    Py_INCREF(Py_None);
    result = Py_None;
done:
    if (tv) release(tv, g);
    PyMem_Free(tv);
    Py_XDECREF(seq);
    release(v, 2);
    release(b, 4);
    return result;
}

/* -- the endpoint Jacobian ---------------------------------------------------------- */

/* jacobian(p_e, oMi, joints, columns, revolute, axes, out)
 *
 * p_e (n, 3): the endpoints [m]; oMi (n, nj, 4, 4): the joint placements; joints,
 * columns, revolute (k,) int64: the moving joints, their columns in q and 1 for a
 * revolute one; axes (k, 3): their unit axes in their own frames. Written: out (n, 6,
 * nv), linear then angular rows in base-frame axes: a revolute joint's column is (w x
 * (p_e - t_i), w), w = R_i a; a prismatic one's (R_i a, 0); other columns zero. */
static PyObject *jacobian(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 7) {
        PyErr_SetString(PyExc_TypeError, "jacobian takes 7 arguments");
        return NULL;
    }
    Buf b[5]; /* joints, columns, revolute, axes, out */
    memset(b, 0, sizeof b);
    Buf v[2]; /* p_e, oMi */
    memset(v, 0, sizeof v);
    PyObject *result = NULL;
    if (take(args[2], &b[0], 1, 0, -1, "joints") < 0) goto done;
    const Py_ssize_t nk = ITEMS(b[0]);
    const Py_ssize_t sp[2] = {-1, 3};
    if (take(args[3], &b[1], 1, 0, nk, "columns") < 0 ||
        take(args[4], &b[2], 1, 0, nk, "revolute") < 0 ||
        take(args[5], &b[3], 0, 0, 3 * nk, "axes") < 0 ||
        take_strided(args[0], &v[0], 2, sp, "p_e") < 0)
        goto done;
    const Py_ssize_t n = v[0].view.shape[0];
    const Py_ssize_t s4[4] = {n, -1, 4, 4};
    if (take_strided(args[1], &v[1], 4, s4, "oMi") < 0 || take(args[6], &b[4], 0, 1, -1, "out") < 0)
        goto done;
    const Py_ssize_t nj = v[1].view.shape[1];
    const Py_ssize_t nv = n ? ITEMS(b[4]) / (6 * n) : 0;
    if (nv * 6 * n != ITEMS(b[4])) {
        PyErr_SetString(PyExc_ValueError, "out: expected (n, 6, nv)");
        goto done;
    }
    const long long *joints = L(b[0]), *columns = L(b[1]), *revolute = L(b[2]);
    for (Py_ssize_t j = 0; j < nk; j++)
        if (joints[j] < 0 || joints[j] >= nj || columns[j] < 0 || (n && columns[j] >= nv)) {
            PyErr_SetString(PyExc_ValueError, "joints or columns out of range");
            goto done;
        }
    const double *axes = D(b[3]);
    double *out = D(b[4]);
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t k = 0; k < n; k++) {
        double *jk = out + 6 * nv * k;
        memset(jk, 0, 6 * nv * sizeof(double));
        double p[3], M[16];
        for (int c = 0; c < 3; c++) p[c] = AT(v[0], k * ST(v[0], 0) + c * ST(v[0], 1));
        for (Py_ssize_t j = 0; j < nk; j++) {
            load44(&v[1], k, joints[j], M);
            const double *a = axes + 3 * j;
            double w[3];
            for (int r = 0; r < 3; r++)
                w[r] = (M[4 * r] * a[0] + M[4 * r + 1] * a[1]) + M[4 * r + 2] * a[2];
            const Py_ssize_t col = columns[j];
            if (!revolute[j]) {
                for (int r = 0; r < 3; r++) jk[r * nv + col] = w[r];
                continue;
            }
            const double l[3] = {p[0] - M[3], p[1] - M[7], p[2] - M[11]};
            jk[0 * nv + col] = w[1] * l[2] - w[2] * l[1];
            jk[1 * nv + col] = w[2] * l[0] - w[0] * l[2];
            jk[2 * nv + col] = w[0] * l[1] - w[1] * l[0];
            for (int r = 0; r < 3; r++) jk[(3 + r) * nv + col] = w[r];
        }
    }
    Py_END_ALLOW_THREADS
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(v, 2);
    release(b, 5);
    return result;
}

/* -- one joint's turn --------------------------------------------------------------- */

/* turn_joint(place, subspace, turn): the placements place (n, 4, 4), C-contiguous, moved
 * in place by turn (n,) along the motion subspace (6,) (the step chain applies). */
static PyObject *turn_joint(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 3) {
        PyErr_SetString(PyExc_TypeError, "turn_joint takes 3 arguments");
        return NULL;
    }
    Buf b[3];
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    if (take(args[2], &b[2], 0, 0, -1, "turn") < 0) goto done;
    const Py_ssize_t n = ITEMS(b[2]);
    if (take(args[0], &b[0], 0, 1, 16 * n, "place") < 0 ||
        take(args[1], &b[1], 0, 0, 6, "subspace") < 0)
        goto done;
    double *place = D(b[0]);
    const double *s = D(b[1]), *t = D(b[2]);
    for (Py_ssize_t k = 0; k < n; k++) turn_into(place + 16 * k, s, t[k]);
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(b, 3);
    return result;
}

/* -- module ------------------------------------------------------------------------- */

/* link_tips(oMi_r, oMi_d, joints, jRb, axes, spans, tip_disp, tip_rotvec, tip_rigid,
 *           tip_deflected, elastic_u, elastic_r)
 *
 * One pose's flexible links' tips (boomkit.deflection.Engine.pose_state): the joints'
 * rigid and deflected placements (nj, 4, 4), each link's joint (l,) int64, jRb (l, 3, 3),
 * span axis in its joint frame (l, 3), span (l,), its tip's displacement and rotation
 * vector in its beam frame (l, 3). With R, R_d the joint's rigid and deflected rotations,
 * u = jRb d and a tip at s = L e: written (l, 3) each the rigid tip R s + t, the deflected
 * one R_d (s + u) + t_d, and the elastic displacement R u and rotation R (jRb r), in base
 * axes. Products summed left to right. */
static PyObject *link_tips(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 12) {
        PyErr_SetString(PyExc_TypeError, "link_tips takes 12 arrays");
        return NULL;
    }
    Buf b[12];
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    if (take(args[2], &b[2], 1, 0, -1, "joints") < 0) goto done;
    const Py_ssize_t nl = ITEMS(b[2]);
    if (take(args[0], &b[0], 0, 0, -1, "oMi_r") < 0) goto done;
    const Py_ssize_t nj = ITEMS(b[0]) / 16;
    if (nj * 16 != ITEMS(b[0]) || take(args[1], &b[1], 0, 0, 16 * nj, "oMi_d") < 0 ||
        take(args[3], &b[3], 0, 0, 9 * nl, "jRb") < 0 ||
        take(args[4], &b[4], 0, 0, 3 * nl, "axes") < 0 ||
        take(args[5], &b[5], 0, 0, nl, "spans") < 0 ||
        take(args[6], &b[6], 0, 0, 3 * nl, "tip_disp") < 0 ||
        take(args[7], &b[7], 0, 0, 3 * nl, "tip_rotvec") < 0)
        goto done;
    for (int j = 8; j < 12; j++)
        if (take(args[j], &b[j], 0, 1, 3 * nl, "out") < 0) goto done;
    {
        const long long *joints = L(b[2]);
        for (Py_ssize_t k = 0; k < nl; k++)
            if (joints[k] < 0 || joints[k] >= nj) {
                PyErr_SetString(PyExc_ValueError, "joints: out of range");
                goto done;
            }
        const double *Mr = D(b[0]), *Md = D(b[1]), *jRb = D(b[3]), *axes = D(b[4]);
        const double *spans = D(b[5]), *d = D(b[6]), *rv = D(b[7]);
        double *rigid = D(b[8]), *bent = D(b[9]), *eu = D(b[10]), *er = D(b[11]);
        for (Py_ssize_t k = 0; k < nl; k++) {
            const double *R = Mr + 16 * joints[k], *Rd = Md + 16 * joints[k], *J = jRb + 9 * k;
            double u[3], r[3], tip[3], along[3];
            for (int i = 0; i < 3; i++) {
                u[i] = (J[3 * i] * d[3 * k] + J[3 * i + 1] * d[3 * k + 1]) + J[3 * i + 2] * d[3 * k + 2];
                r[i] = (J[3 * i] * rv[3 * k] + J[3 * i + 1] * rv[3 * k + 1]) + J[3 * i + 2] * rv[3 * k + 2];
                tip[i] = axes[3 * k + i] * spans[k];
            }
            for (int i = 0; i < 3; i++) along[i] = tip[i] + u[i];
            for (int i = 0; i < 3; i++) {
                const double *row = R + 4 * i, *row_d = Rd + 4 * i;
                rigid[3 * k + i] = ((row[0] * tip[0] + row[1] * tip[1]) + row[2] * tip[2]) + row[3];
                bent[3 * k + i] =
                    ((row_d[0] * along[0] + row_d[1] * along[1]) + row_d[2] * along[2]) + row_d[3];
                eu[3 * k + i] = (row[0] * u[0] + row[1] * u[1]) + row[2] * u[2];
                er[3 * k + i] = (row[0] * r[0] + row[1] * r[1]) + row[2] * r[2];
            }
        }
    }
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(b, 12);
    return result;
}

static PyMethodDef methods[] = {
    {"sections", (PyCFunction)(void (*)(void))sections, METH_FASTCALL,
     "sections(responses, link, site, jRb, axis, out): the section transforms, into out."},
    {"chain", (PyCFunction)(void (*)(void))chain, METH_FASTCALL,
     "chain(liMi, oMi, placed, parents, joint_at, turn_of, turns, subspace, frame_joints, "
     "frame_placements, frame_at, oD, oMf_r, oMf_d): the deflected joints and frames, "
     "into the last three."},
    {"bent", (PyCFunction)(void (*)(void))bent, METH_FASTCALL,
     "bent(liMi, oD, parents, riding, giving, transforms, out): each joint's deflected "
     "placement in its parent's, into out."},
    {"jacobian", (PyCFunction)(void (*)(void))jacobian, METH_FASTCALL,
     "jacobian(p_e, oMi, joints, columns, revolute, axes, out): the endpoint Jacobian of "
     "a chain of joint placements, into out."},
    {"turn_joint", (PyCFunction)(void (*)(void))turn_joint, METH_FASTCALL,
     "turn_joint(place, subspace, turn): placements turned along a joint's motion, in "
     "place."},
    {"link_tips", (PyCFunction)(void (*)(void))link_tips, METH_FASTCALL,
     "link_tips(oMi_r, oMi_d, joints, jRb, axes, spans, tip_disp, tip_rotvec, tip_rigid, "
     "tip_deflected, elastic_u, elastic_r): one pose's links' tips in base axes."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "boomkit._chain",
    "The deflected chain of boomkit's engine (see boomkit/_chain.c).", -1, methods,
    NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__chain(void) { return boomkit_module(&module); }
