/* The flexible links' loads and their responses, for n poses at once.
 *
 * boomkit.statics (LoadCase.kernel_plan) writes each link's pose-independent data into
 * the tables these read; boomkit.deflection (Engine.responses) its influence matrices.
 * Every link is a cantilever clamped at its joint; its loads are linear in one input
 * row per pose (statics._Inputs): gravity, the child joints' wrenches, the force per
 * length, the point forces and the cylinders' pushes, all in the joint's frame. For a
 * link of fixed geometry they are that row times a constant matrix, and its responses
 * at its sections are the packed loads times another.
 */
#include "_kernels.h"

/* The LINE columns of a force per length: its base-frame vector (3), the link's span axis
 * in its joint frame (3), whether only its part normal to the span acts (0/1), its scale. */
#define LINE 8

/* A force per length in the joint frame of the placement m [N/m]: s R^T v, where a
 * normal one keeps v - (a.v) a of v, a = R e the span axis in the base frame. */
static inline void per_length(const double *m, const double *line, double *out) {
    double v[3] = {line[0], line[1], line[2]};
    if (line[6] != 0.0) {
        double a[3];
        rotate(m, line + 3, a);
        const double along = (a[0] * v[0] + a[1] * v[1]) + a[2] * v[2];
        for (int r = 0; r < 3; r++) v[r] = v[r] - along * a[r];
    }
    rotate_back(m, v, out);
    for (int c = 0; c < 3; c++) out[c] = out[c] * line[7];
}

/* out[j] = sum_i in[i] M[i ld + j] (j < width), summed in i order from its first term;
 * zero for no rows. Every term is added, zeros too (0 x inf is NaN, as it should be).
 * Eight columns at a time (then four, two, one), their sums held apart (the compiler
 * pairs them into vector registers; each column's sum is still the same sum in the same
 * order). */
static inline void product(const double *restrict in, Py_ssize_t rows, const double *restrict M,
                           Py_ssize_t ld, Py_ssize_t width, double *restrict out) {
    if (rows == 0) {
        for (Py_ssize_t j = 0; j < width; j++) out[j] = 0.0;
        return;
    }
    const double a0 = in[0];
    Py_ssize_t j = 0;
    for (; j + 8 <= width; j += 8) {
        const double *m = M + j;
        /* Named, so that they stay in registers. */
        double s0 = a0 * m[0], s1 = a0 * m[1], s2 = a0 * m[2], s3 = a0 * m[3];
        double s4 = a0 * m[4], s5 = a0 * m[5], s6 = a0 * m[6], s7 = a0 * m[7];
        for (Py_ssize_t i = 1; i < rows; i++) {
            const double a = in[i];
            m += ld;
            s0 += a * m[0];
            s1 += a * m[1];
            s2 += a * m[2];
            s3 += a * m[3];
            s4 += a * m[4];
            s5 += a * m[5];
            s6 += a * m[6];
            s7 += a * m[7];
        }
        out[j] = s0;
        out[j + 1] = s1;
        out[j + 2] = s2;
        out[j + 3] = s3;
        out[j + 4] = s4;
        out[j + 5] = s5;
        out[j + 6] = s6;
        out[j + 7] = s7;
    }
    if (j + 4 <= width) {
        const double *m = M + j;
        double s0 = a0 * m[0], s1 = a0 * m[1], s2 = a0 * m[2], s3 = a0 * m[3];
        for (Py_ssize_t i = 1; i < rows; i++) {
            const double a = in[i];
            m += ld;
            s0 += a * m[0];
            s1 += a * m[1];
            s2 += a * m[2];
            s3 += a * m[3];
        }
        out[j] = s0;
        out[j + 1] = s1;
        out[j + 2] = s2;
        out[j + 3] = s3;
        j += 4;
    }
    if (j + 2 <= width) {
        const double *m = M + j;
        double s0 = a0 * m[0], s1 = a0 * m[1];
        for (Py_ssize_t i = 1; i < rows; i++) {
            const double a = in[i];
            m += ld;
            s0 += a * m[0];
            s1 += a * m[1];
        }
        out[j] = s0;
        out[j + 1] = s1;
        j += 2;
    }
    if (j < width) {
        double s = a0 * M[j];
        for (Py_ssize_t i = 1; i < rows; i++) s += in[i] * M[i * ld + j];
        out[j] = s;
    }
}

/* Whether [start, start + count) lies in [0, size). */
static inline int inside(long long start, long long count, Py_ssize_t size) {
    return start >= 0 && count >= 0 && start <= (long long)size &&
           count <= (long long)size - start;
}

/* The placements' (n, joints, 4, 4) shape: n and joints, or -1 (a ValueError set). */
static Py_ssize_t placement_shape(const Buf *b, const char *name, Py_ssize_t *joints) {
    const Py_buffer *v = &b->view;
    if (v->ndim != 4 || v->shape[2] != 4 || v->shape[3] != 4) {
        PyErr_Format(PyExc_ValueError, "%s: expected an (n, joints, 4, 4) array", name);
        return -1;
    }
    *joints = v->shape[1];
    return v->shape[0];
}

/* -- external wrenches -------------------------------------------------------------- */

/* The EXT_LINE columns of a force per length on a link, after its LINE columns: the
 * span L [m] and the span's centre in the joint frame [m] (3). */
#define EXT_LINE (LINE + 4)

/* external(oMi, index, values, fext)
 *
 * oMi (n, nj, 4, 4); index int64: a and b, the counts of forces per length and of point
 * forces, then the joint of each force per length's link (a) and of each point force
 * (b); values float64: each force per length's EXT_LINE columns (a), then each point
 * force's point in its joint's frame [m] and base-frame force [N] (b x 6). Written: fext
 * (n, nj, 6), the external wrench (force, moment about the joint origin) on each joint's
 * body in its frame: per force per length its resultant q L at the span's centre, q its
 * per_length; per point force R^T f at its point; each added in the order given. */
static PyObject *external(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 4) {
        PyErr_SetString(PyExc_TypeError, "external takes 4 arrays");
        return NULL;
    }
    Buf b[4];
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    Py_ssize_t nj = 0;
    if (take(args[0], &b[0], 0, 0, -1, "oMi") < 0) goto done;
    const Py_ssize_t n = placement_shape(&b[0], "oMi", &nj);
    if (n < 0 || take(args[1], &b[1], 1, 0, -1, "index") < 0 ||
        take(args[2], &b[2], 0, 0, -1, "values") < 0 ||
        take(args[3], &b[3], 0, 1, n * nj * 6, "fext") < 0)
        goto done;
    const long long *index = L(b[1]);
    const Py_ssize_t ni = ITEMS(b[1]);
    if (ni < 2 || !inside(0, index[0], ni) || !inside(0, index[1], ni) ||
        ni != 2 + index[0] + index[1] || ITEMS(b[2]) != EXT_LINE * index[0] + 6 * index[1]) {
        PyErr_SetString(PyExc_ValueError, "index and values: not the sizes their counts say");
        goto done;
    }
    const Py_ssize_t na = index[0], nb = index[1];
    const long long *lj = index + 2, *pj = lj + na;
    for (Py_ssize_t i = 0; i < na + nb; i++)
        if (lj[i] < (i < na ? 1 : 0) || lj[i] >= nj) {
            PyErr_SetString(PyExc_ValueError, "index: a joint out of range");
            goto done;
        }
    const double *oMi = D(b[0]), *lines = D(b[2]), *points = lines + EXT_LINE * na;
    double *fext = D(b[3]);
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t k = 0; k < n; k++) {
        const double *oi = oMi + k * nj * 16;
        double *fk = fext + k * nj * 6;
        memset(fk, 0, nj * 6 * sizeof(double));
        for (Py_ssize_t i = 0; i < na; i++) {
            const double *line = lines + EXT_LINE * i, *centre = line + LINE + 1;
            double *w = fk + 6 * lj[i];
            double f[3];
            per_length(oi + 16 * lj[i], line, f);
            for (int r = 0; r < 3; r++) f[r] = f[r] * line[LINE];
            w[0] += f[0];
            w[1] += f[1];
            w[2] += f[2];
            w[3] += centre[1] * f[2] - centre[2] * f[1];
            w[4] += centre[2] * f[0] - centre[0] * f[2];
            w[5] += centre[0] * f[1] - centre[1] * f[0];
        }
        for (Py_ssize_t i = 0; i < nb; i++) {
            const double *p = points + 6 * i;
            double *w = fk + 6 * pj[i];
            double f[3];
            rotate_back(oi + 16 * pj[i], p + 3, f);
            w[0] += f[0];
            w[1] += f[1];
            w[2] += f[2];
            w[3] += p[1] * f[2] - p[2] * f[1];
            w[4] += p[2] * f[0] - p[0] * f[2];
            w[5] += p[0] * f[1] - p[1] * f[0];
        }
    }
    Py_END_ALLOW_THREADS
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(b, 4);
    return result;
}

/* -- the links' loads --------------------------------------------------------------- */

/* The LINK columns of a link's row in the loads kernel's index: its joint; where its
 * inputs start in an input row and their count; its child joints, forces per length,
 * point forces and cylinder attachments (each a count and the first's row in its
 * table); for a link of fixed geometry, where its matrix starts in the values (else
 * -1), its packed loads' width (6 + 6k + 3r), its point loads k and ramps r, where its
 * columns start in a block row and where its k + r constants (the points' then the
 * ramps' positions [m]) start in the values. */
enum {
    JOINT,
    IN_AT,
    IN_SIZE,
    CHILDREN,
    CHILD_AT,
    LINES,
    LINE_AT,
    POINTS,
    POINT_AT,
    DRIVES,
    DRIVE_AT,
    MATRIX_AT,
    WIDTH,
    LOADS_K,
    RAMPS_R,
    BLOCK_AT,
    CONST_AT,
    LINK
};

/* loads(liMi, oMi, wrench, spans, force, direction, held, index, values, inputs, block)
 *
 * Per pose (n): liMi, oMi (n, nj, 4, 4); wrench (n, nj, 6), what each joint transmits
 * to its subtree in its frame (RNEA); spans (n, nl) [m]; the cylinders' axial forces
 * force (n, m) [N], their directions direction (n, m, 3) and wrenches on their driven
 * subtrees held (n, m, 6), in their driven joints' frames, or three None without
 * cylinders. The model's: index int64, the counts nl, c, d, e, f, then the links (nl x
 * LINK), the child joints (c x 2: the joint, the cylinder driving it or -1), the
 * cylinder attachments (d x 3: the cylinder, whether it is the rod end (1) or the base
 * (0), the cylinder's driven joint); values float64, gravity (3) [m/s^2], the forces per
 * length (e x LINE), the point forces' base-frame forces (f x 3) [N], then the matrices
 * and constants the links point to.
 *
 * Written: inputs (n, total), every link's input row at its IN_AT: R^T g; per child c,
 * -(R_c (w_c - h_c)) (force, then moment), R_c its rotation in liMi, h_c its cylinder's
 * held wrench or zero; the sum of its forces per length (per_length); per point force
 * R^T f; per attachment F d at a rod end, -(R_p F d) at a base (R_p the driven joint's
 * rotation in liMi). For each link of fixed geometry, in block (n, width) at its
 * BLOCK_AT: its span, its input row times its matrix (product), its constants. */
static PyObject *loads(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 11) {
        PyErr_SetString(PyExc_TypeError, "loads takes 11 arguments");
        return NULL;
    }
    Buf b[11];
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    Py_ssize_t nj = 0, nj2 = 0;
    if (take(args[0], &b[0], 0, 0, -1, "liMi") < 0 || take(args[1], &b[1], 0, 0, -1, "oMi") < 0)
        goto done;
    const Py_ssize_t n = placement_shape(&b[0], "liMi", &nj);
    if (n < 0 || placement_shape(&b[1], "oMi", &nj2) < 0) goto done;
    if (b[1].view.shape[0] != n || nj2 != nj) {
        PyErr_SetString(PyExc_ValueError, "liMi and oMi: not the same shape");
        goto done;
    }
    if (take(args[7], &b[7], 1, 0, -1, "index") < 0 ||
        take(args[8], &b[8], 0, 0, -1, "values") < 0 ||
        take(args[9], &b[9], 0, 1, -1, "inputs") < 0 ||
        take(args[10], &b[10], 0, 1, -1, "block") < 0)
        goto done;
    const long long *index = L(b[7]);
    const Py_ssize_t ni = ITEMS(b[7]), nv = ITEMS(b[8]);
    int sized = ni >= 5;
    /* Counts bounded by their arrays first, so that no product below overflows. */
    for (int i = 0; sized && i < 5; i++) sized = index[i] >= 0 && index[i] <= (i < 3 ? ni : nv);
    if (!sized || ni != 5 + LINK * index[0] + 2 * index[1] + 3 * index[2] ||
        nv < 3 + LINE * index[3] + 3 * index[4]) {
        PyErr_SetString(PyExc_ValueError, "index and values: not the sizes their counts say");
        goto done;
    }
    const Py_ssize_t nl = index[0], nc = index[1], nd = index[2], ne = index[3], nf = index[4];
    if (take(args[2], &b[2], 0, 0, n * nj * 6, "wrench") < 0 ||
        take(args[3], &b[3], 0, 0, n * nl, "spans") < 0)
        goto done;
    Py_ssize_t m = 0;
    const int cylinders = args[4] != Py_None;
    if (cylinders) {
        if (take(args[4], &b[4], 0, 0, -1, "force") < 0) goto done;
        if (b[4].view.ndim != 2 || b[4].view.shape[0] != n) {
            PyErr_SetString(PyExc_ValueError, "force: expected an (n, cylinders) array");
            goto done;
        }
        m = b[4].view.shape[1];
        if (take(args[5], &b[5], 0, 0, n * m * 3, "direction") < 0 ||
            take(args[6], &b[6], 0, 0, n * m * 6, "held") < 0)
            goto done;
    } else if (args[5] != Py_None || args[6] != Py_None) {
        PyErr_SetString(PyExc_TypeError, "force, direction, held: all arrays or all None");
        goto done;
    }
    if (b[9].view.ndim != 2 || b[9].view.shape[0] != n || b[10].view.ndim != 2 ||
        b[10].view.shape[0] != n) {
        PyErr_SetString(PyExc_ValueError, "inputs and block: expected (n, width) arrays");
        goto done;
    }
    const Py_ssize_t total = b[9].view.shape[1], width = b[10].view.shape[1];
    const long long *links = index + 5, *children = links + LINK * nl;
    const long long *drives = children + 2 * nc;
    /* Every index in range, every piece inside its array: a bad table is refused here. */
    for (Py_ssize_t l = 0; l < nl; l++) {
        const long long *k = links + LINK * l;
        /* Counts bounded by their tables before any sum or product of them. */
        int ok = k[JOINT] >= 1 && k[JOINT] < nj && inside(k[IN_AT], k[IN_SIZE], total) &&
                 inside(k[CHILD_AT], k[CHILDREN], nc) && inside(k[LINE_AT], k[LINES], ne) &&
                 inside(k[POINT_AT], k[POINTS], nf) && inside(k[DRIVE_AT], k[DRIVES], nd) &&
                 k[IN_SIZE] == 6 + 6 * k[CHILDREN] + 3 * k[POINTS] + 3 * k[DRIVES];
        if (ok && k[MATRIX_AT] >= 0)
            ok = inside(0, k[WIDTH], width) && inside(0, k[LOADS_K], width) &&
                 inside(0, k[RAMPS_R], width) &&
                 k[WIDTH] == 6 + 6 * k[LOADS_K] + 3 * k[RAMPS_R] &&
                 inside(k[MATRIX_AT], k[IN_SIZE] * k[WIDTH], nv) &&
                 inside(k[BLOCK_AT], 1 + k[WIDTH] + k[LOADS_K] + k[RAMPS_R], width) &&
                 inside(k[CONST_AT], k[LOADS_K] + k[RAMPS_R], nv);
        for (long long i = 0; ok && i < k[CHILDREN]; i++) {
            const long long *c = children + 2 * (k[CHILD_AT] + i);
            ok = c[0] >= 1 && c[0] < nj && c[1] >= -1 && c[1] < m;
        }
        for (long long i = 0; ok && i < k[DRIVES]; i++) {
            const long long *d = drives + 3 * (k[DRIVE_AT] + i);
            ok = d[0] >= 0 && d[0] < m && d[2] >= 1 && d[2] < nj;
        }
        if (!ok) {
            PyErr_Format(PyExc_ValueError, "index: link %zd out of range of the tables", l);
            goto done;
        }
    }
    const double *liMi = D(b[0]), *oMi = D(b[1]), *wrench = D(b[2]), *spans = D(b[3]);
    const double *force = cylinders ? D(b[4]) : NULL, *direction = cylinders ? D(b[5]) : NULL;
    const double *held = cylinders ? D(b[6]) : NULL, *values = D(b[8]);
    const double *g = values, *lines = values + 3, *points = lines + LINE * ne;
    double *inputs = D(b[9]), *block = D(b[10]);
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t p = 0; p < n; p++) {
        const double *li = liMi + p * nj * 16, *oi = oMi + p * nj * 16, *w = wrench + p * nj * 6;
        for (Py_ssize_t l = 0; l < nl; l++) {
            const long long *k = links + LINK * l;
            const double *Rj = oi + 16 * k[JOINT];
            double *in = inputs + p * total + k[IN_AT];
            rotate_back(Rj, g, in);
            double *child = in + 3;
            for (long long i = 0; i < k[CHILDREN]; i++) {
                const long long *c = children + 2 * (k[CHILD_AT] + i);
                const double *wc = w + 6 * c[0];
                double through[6], turned[6];
                for (int t = 0; t < 6; t++) through[t] = wc[t];
                if (c[1] >= 0) {
                    /* Through the pin: what the cylinder does not carry. */
                    const double *h = held + 6 * (p * m + c[1]);
                    for (int t = 0; t < 6; t++) through[t] = wc[t] - h[t];
                }
                rotate(li + 16 * c[0], through, turned);
                rotate(li + 16 * c[0], through + 3, turned + 3);
                for (int t = 0; t < 6; t++) child[6 * i + t] = -turned[t];
            }
            double *line = child + 6 * k[CHILDREN];
            line[0] = line[1] = line[2] = 0.0;
            for (long long i = 0; i < k[LINES]; i++) {
                double q[3];
                per_length(Rj, lines + LINE * (k[LINE_AT] + i), q);
                for (int t = 0; t < 3; t++) line[t] = i ? line[t] + q[t] : q[t];
            }
            double *point = line + 3;
            for (long long i = 0; i < k[POINTS]; i++)
                rotate_back(Rj, points + 3 * (k[POINT_AT] + i), point + 3 * i);
            double *push = point + 3 * k[POINTS];
            for (long long i = 0; i < k[DRIVES]; i++) {
                const long long *d = drives + 3 * (k[DRIVE_AT] + i);
                const double F = force[p * m + d[0]], *dir = direction + 3 * (p * m + d[0]);
                double f[3] = {F * dir[0], F * dir[1], F * dir[2]}, turned[3];
                if (d[1]) {
                    for (int t = 0; t < 3; t++) push[3 * i + t] = f[t];
                } else {
                    /* The base, in the parent joint's frame, pushed the other way. */
                    rotate(li + 16 * d[2], f, turned);
                    for (int t = 0; t < 3; t++) push[3 * i + t] = -turned[t];
                }
            }
            if (k[MATRIX_AT] < 0) continue;
            double *out = block + p * width + k[BLOCK_AT];
            out[0] = spans[p * nl + l];
            product(in, k[IN_SIZE], values + k[MATRIX_AT], k[WIDTH], k[WIDTH], out + 1);
            memcpy(out + 1 + k[WIDTH], values + k[CONST_AT],
                   (size_t)(k[LOADS_K] + k[RAMPS_R]) * sizeof(double));
        }
    }
    Py_END_ALLOW_THREADS
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(b, 11);
    return result;
}

/* -- the links' responses ----------------------------------------------------------- */

/* The RESPONSE columns of a link's row in `plan`: where its packed loads start in a row
 * of u and their count (the rows of its influence matrix), where that matrix starts in
 * the values, its first section among all and how many, where their positions start in
 * the values. */
enum { U_AT, U_ROWS, INFLUENCE_AT, SECTION_AT, SECTIONS, X_AT, RESPONSE };

/* responses(u, plan, values, disp, rot, x)
 *
 * u (n, w): the links' packed loads (q_root, q_tip, forces, moments, ramps, beam
 * frame); plan (links, RESPONSE) int64; values float64, the influence matrices and
 * section positions the plan points to. Written, for every link's s sections from its
 * SECTION_AT: disp and rot (n, S, 3), its packed loads times its influence matrix
 * (U_ROWS x 6 s: the displacements [m], then the rotation vectors [rad], product), and
 * x (n, S), their positions [m]. */
static PyObject *responses(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 6) {
        PyErr_SetString(PyExc_TypeError, "responses takes 6 arrays");
        return NULL;
    }
    Buf b[6];
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    if (take(args[0], &b[0], 0, 0, -1, "u") < 0 || take(args[1], &b[1], 1, 0, -1, "plan") < 0 ||
        take(args[2], &b[2], 0, 0, -1, "values") < 0 ||
        take(args[5], &b[5], 0, 1, -1, "x") < 0)
        goto done;
    if (b[0].view.ndim != 2 || b[5].view.ndim != 2) {
        PyErr_SetString(PyExc_ValueError, "u and x: expected (n, w) and (n, S) arrays");
        goto done;
    }
    const Py_ssize_t n = b[0].view.shape[0], w = b[0].view.shape[1], S = b[5].view.shape[1];
    if (b[5].view.shape[0] != n) {
        PyErr_SetString(PyExc_ValueError, "u and x: not n rows each");
        goto done;
    }
    if (take(args[3], &b[3], 0, 1, n * S * 3, "disp") < 0 ||
        take(args[4], &b[4], 0, 1, n * S * 3, "rot") < 0)
        goto done;
    const Py_ssize_t nl = ITEMS(b[1]) / RESPONSE, nv = ITEMS(b[2]);
    if (nl * RESPONSE != ITEMS(b[1])) {
        PyErr_SetString(PyExc_ValueError, "plan: expected (links, RESPONSE) items");
        goto done;
    }
    const long long *plan = L(b[1]);
    for (Py_ssize_t l = 0; l < nl; l++) {
        const long long *k = plan + RESPONSE * l;
        if (!(inside(k[U_AT], k[U_ROWS], w) && inside(0, k[SECTIONS], S) &&
              inside(k[INFLUENCE_AT], k[U_ROWS] * 6 * k[SECTIONS], nv) &&
              inside(k[SECTION_AT], k[SECTIONS], S) && inside(k[X_AT], k[SECTIONS], nv))) {
            PyErr_Format(PyExc_ValueError, "plan: link %zd out of range of the arrays", l);
            goto done;
        }
    }
    const double *u = D(b[0]), *values = D(b[2]);
    double *disp = D(b[3]), *rot = D(b[4]), *x = D(b[5]);
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t p = 0; p < n; p++) {
        for (Py_ssize_t l = 0; l < nl; l++) {
            const long long *k = plan + RESPONSE * l;
            const double *in = u + p * w + k[U_AT], *M = values + k[INFLUENCE_AT];
            const Py_ssize_t cols = 6 * k[SECTIONS], half = 3 * k[SECTIONS];
            const Py_ssize_t at = p * S + k[SECTION_AT];
            product(in, k[U_ROWS], M, cols, half, disp + 3 * at);
            product(in, k[U_ROWS], M + half, cols, half, rot + 3 * at);
            memcpy(x + at, values + k[X_AT], (size_t)k[SECTIONS] * sizeof(double));
        }
    }
    Py_END_ALLOW_THREADS
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(b, 6);
    return result;
}

/* -- Euler ratios -------------------------------------------------------------------- */

/* max(v, 0), NaN kept (numpy's maximum). */
static inline double positive(double v) { return v < 0.0 ? 0.0 : v; }

/* The ratios (n, l) into o from each link's seven views (length, q_root, q_tip, forces,
 * positions, ramps, ramp_positions): the formula of euler() below, written once. */
static void euler_rows(const Buf *views, Py_ssize_t nl, Py_ssize_t n, const double *EI,
                       double critical, double *o) {
    const double pi2 = Py_MATH_PI * Py_MATH_PI;
    for (Py_ssize_t i = 0; i < n; i++)
        for (Py_ssize_t k = 0; k < nl; k++) {
            const Buf *v = &views[7 * k];
            const double L = at3(&v[0], i, 0, 0);
            double point = 0.0;
            for (Py_ssize_t j = 0; j < v[3].view.shape[1]; j++) {
                const double a = at3(&v[4], i, j, 0);
                point += ((positive(-at3(&v[3], i, j, 0)) * 4.0) * a) * a;
            }
            point /= pi2 * EI[k];
            double axial = (L * (at3(&v[1], i, 0, 0) + at3(&v[2], i, 0, 0))) / 2.0;
            const Py_ssize_t r = v[5].view.shape[1];
            if (r) {
                double sum = 0.0;
                for (Py_ssize_t j = 0; j < r; j++) {
                    const double span = L - at3(&v[6], i, j, 0);
                    sum += (at3(&v[5], i, j, 0) * span) * span;
                }
                axial = axial + sum / 2.0;
            }
            o[i * nl + k] = point + ((positive(-axial) * L) * L) / (critical * EI[k]);
        }
}

/* euler(ei, critical, loads, out): each link's compression over its Euler load.
 *
 * ei (l,) [N m^2], the smaller of each link's two; critical: the critical total weight of
 * a uniform cantilever over EI/L^2 (7.837); loads: per link the tuple (length (n,),
 * q_root (n, 3), q_tip (n, 3), forces (n, k, 3), positions (n, k), ramps (n, r, 3),
 * ramp_positions (n, r)), beam frame, any strides; written out (n, l):
 *   sum_j max(-F_j,x, 0) 4 a_j^2 / (pi^2 EI) + max(-A, 0) L^2 / (critical EI),
 * A = L (q_root,x + q_tip,x) / 2 + sum_i ramp_i,x (L - s_i)^2 / 2 the axial part of the
 * distributed load's resultant (boomkit.statics.euler_ratios). */
static PyObject *euler(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 4) {
        PyErr_SetString(PyExc_TypeError, "euler takes 4 arguments");
        return NULL;
    }
    Buf ei = {0}, out = {0};
    Buf *views = NULL;
    PyObject *seq = NULL, *result = NULL;
    Py_ssize_t nl = 0, taken = 0;
    const double critical = PyFloat_AsDouble(args[1]);
    if (critical == -1.0 && PyErr_Occurred()) return NULL;
    if (take(args[0], &ei, 0, 0, -1, "ei") < 0) goto done;
    nl = ITEMS(ei);
    seq = PySequence_Fast(args[2], "loads: expected a sequence of tuples");
    if (!seq) goto done;
    if (PySequence_Fast_GET_SIZE(seq) != nl) {
        PyErr_SetString(PyExc_ValueError, "loads: expected one tuple per link of ei");
        goto done;
    }
    if (take(args[3], &out, 0, 1, -1, "out") < 0) goto done;
    const Py_ssize_t n = out.view.ndim == 2 ? out.view.shape[0] : -1;
    if (n < 0 || out.view.shape[1] != nl) {
        PyErr_SetString(PyExc_ValueError, "out: expected (n, links)");
        goto done;
    }
    views = PyMem_Calloc(7 * (nl ? nl : 1), sizeof(Buf));
    if (!views) {
        PyErr_NoMemory();
        goto done;
    }
    static const int dims[7] = {1, 2, 2, 3, 2, 3, 2};
    static const char *names[7] = {"length", "q_root", "q_tip", "forces", "positions", "ramps",
                                   "ramp_positions"};
    for (Py_ssize_t k = 0; k < nl; k++) {
        PyObject *tuple = PySequence_Fast_GET_ITEM(seq, k);
        if (!PyTuple_Check(tuple) || PyTuple_GET_SIZE(tuple) != 7) {
            PyErr_SetString(PyExc_TypeError, "loads: expected tuples of 7 arrays");
            goto done;
        }
        for (int j = 0; j < 7; j++) {
            Buf *v = &views[7 * k + j];
            const Py_ssize_t shape3[3] = {n, -1, 3};
            const Py_ssize_t shape2[2] = {n, j == 1 || j == 2 ? 3 : -1};
            const Py_ssize_t shape1[1] = {n};
            const Py_ssize_t *shape = dims[j] == 3 ? shape3 : dims[j] == 2 ? shape2 : shape1;
            if (take_strided(PyTuple_GET_ITEM(tuple, j), v, dims[j], shape, names[j]) < 0) goto done;
            taken = 7 * k + j + 1;
        }
        const Py_ssize_t points = views[7 * k + 3].view.shape[1];
        const Py_ssize_t ramps = views[7 * k + 5].view.shape[1];
        if (views[7 * k + 4].view.shape[1] != points || views[7 * k + 6].view.shape[1] != ramps) {
            PyErr_SetString(PyExc_ValueError, "loads: positions and forces, or ramps and their "
                                              "positions, differ in count");
            goto done;
        }
    }
    euler_rows(views, nl, n, D(ei), critical, D(out));
    Py_INCREF(Py_None);
    result = Py_None;
done:
    if (views) {
        release(views, (int)taken);
        PyMem_Free(views);
    }
    Py_XDECREF(seq);
    release(&ei, 1);
    release(&out, 1);
    return result;
}

/* euler_block(ei, critical, block, table, out): euler() of loads the loads kernel packed
 * in block (n, width): per link table (l, 3) int64 (at, k, r), its span at column at, then
 * q_root (3), q_tip (3), the k forces (3 k), the k moments (3 k), the r ramps (3 r), the k
 * positions and the r ramp starts (boomkit.link_loads._Packing). The fields are read as the
 * views of euler() would (the same formula, euler_rows), without making any. */
static PyObject *euler_block(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 5) {
        PyErr_SetString(PyExc_TypeError, "euler_block takes 5 arguments");
        return NULL;
    }
    Buf b[4];
    memset(b, 0, sizeof b);
    Buf *views = NULL;
    Py_ssize_t *dims = NULL;
    PyObject *result = NULL;
    const double critical = PyFloat_AsDouble(args[1]);
    if (critical == -1.0 && PyErr_Occurred()) return NULL;
    if (take(args[0], &b[0], 0, 0, -1, "ei") < 0) goto done;
    const Py_ssize_t nl = ITEMS(b[0]);
    if (take(args[2], &b[1], 0, 0, -1, "block") < 0 ||
        take(args[3], &b[2], 1, 0, 3 * nl, "table") < 0 || take(args[4], &b[3], 0, 1, -1, "out") < 0)
        goto done;
    if (b[1].view.ndim != 2 || b[3].view.ndim != 2 || b[3].view.shape[1] != nl ||
        b[3].view.shape[0] != b[1].view.shape[0]) {
        PyErr_SetString(PyExc_ValueError, "block, out: expected (n, width) and (n, links)");
        goto done;
    }
    const Py_ssize_t n = b[1].view.shape[0], width = b[1].view.shape[1];
    const long long *table = L(b[2]);
    views = PyMem_Calloc(7 * (nl ? nl : 1), sizeof(Buf));
    dims = PyMem_Calloc(7 * 6 * (nl ? nl : 1), sizeof(Py_ssize_t));
    if (!views || !dims) {
        PyErr_NoMemory();
        goto done;
    }
    for (Py_ssize_t k = 0; k < nl; k++) {
        const long long at = table[3 * k], pk = table[3 * k + 1], pr = table[3 * k + 2];
        if (at < 0 || pk < 0 || pr < 0 || at + 7 + 7 * pk + 4 * pr > width) {
            PyErr_SetString(PyExc_ValueError, "table: a link's loads lie outside the block");
            goto done;
        }
        /* Column of each field and its trailing shape (count, 3) or (count,). */
        const long long col[7] = {at, at + 1, at + 4, at + 7, at + 7 + 6 * pk + 3 * pr,
                                  at + 7 + 6 * pk, at + 7 + 7 * pk + 3 * pr};
        const long long count[7] = {0, 0, 0, pk, pk, pr, pr};
        const int ndim[7] = {1, 2, 2, 3, 2, 3, 2};
        for (int j = 0; j < 7; j++) {
            Buf *v = &views[7 * k + j];
            Py_ssize_t *shape = dims + 6 * (7 * k + j), *strides = shape + 3;
            v->view.buf = (char *)b[1].view.buf + col[j] * (Py_ssize_t)sizeof(double);
            v->view.ndim = ndim[j];
            v->view.shape = shape;
            v->view.strides = strides;
            shape[0] = n;
            strides[0] = width * (Py_ssize_t)sizeof(double);
            if (ndim[j] >= 2) {
                shape[1] = (j == 1 || j == 2) ? 3 : (Py_ssize_t)count[j];
                strides[1] = (ndim[j] == 3 ? 3 : 1) * (Py_ssize_t)sizeof(double);
            }
            if (ndim[j] == 3) {
                shape[2] = 3;
                strides[2] = sizeof(double);
            }
        }
    }
    euler_rows(views, nl, n, D(b[0]), critical, D(b[3]));
    Py_INCREF(Py_None);
    result = Py_None;
done:
    PyMem_Free(views);
    PyMem_Free(dims);
    release(b, 4);
    return result;
}

/* -- what a state reads of the responses --------------------------------------------- */

/* tips(responses, sensor_at, axis, tip_disp, tip_rotvec, tip_rotation, sensor_rot): per
 * link its response (x (n, s), disp (n, s, 3), rot (n, s, 3), any strides) and where its
 * sensor sections start (l,) int64, its joint axis in its beam frame (l, 3); written the
 * tips' displacements and rotation vectors (n, l, 3) (the last section's), their rotation
 * about the joint axis r . a (n, l) (left to right onto +0, as numpy's reduction), and the
 * sensors' rotation vectors (n, l, k, 3), k from its shape. */
static PyObject *tips(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 7) {
        PyErr_SetString(PyExc_TypeError, "tips takes 7 arguments");
        return NULL;
    }
    Buf b[6];
    memset(b, 0, sizeof b);
    Buf *views = NULL;
    Py_ssize_t taken = 0;
    PyObject *seq = NULL, *result = NULL;
    if (take(args[1], &b[0], 1, 0, -1, "sensor_at") < 0) goto done;
    const Py_ssize_t nl = ITEMS(b[0]);
    if (take(args[2], &b[1], 0, 0, 3 * nl, "axis") < 0 ||
        take(args[3], &b[2], 0, 1, -1, "tip_disp") < 0 ||
        take(args[6], &b[5], 0, 1, -1, "sensor_rot") < 0)
        goto done;
    if (b[2].view.ndim != 3 || b[2].view.shape[1] != nl || b[5].view.ndim != 4 ||
        b[5].view.shape[1] != nl || b[5].view.shape[0] != b[2].view.shape[0]) {
        PyErr_SetString(PyExc_ValueError, "tip_disp, sensor_rot: expected (n, l, 3), (n, l, k, 3)");
        goto done;
    }
    const Py_ssize_t n = b[2].view.shape[0], ns = b[5].view.shape[2];
    if (take(args[4], &b[3], 0, 1, 3 * n * nl, "tip_rotvec") < 0 ||
        take(args[5], &b[4], 0, 1, n * nl, "tip_rotation") < 0)
        goto done;
    seq = PySequence_Fast(args[0], "responses: expected a sequence");
    if (!seq) goto done;
    if (PySequence_Fast_GET_SIZE(seq) != nl) {
        PyErr_SetString(PyExc_ValueError, "responses: expected one per link");
        goto done;
    }
    views = PyMem_Calloc(2 * (nl ? nl : 1), sizeof(Buf));
    if (!views) {
        PyErr_NoMemory();
        goto done;
    }
    const long long *at = L(b[0]);
    for (Py_ssize_t k = 0; k < nl; k++) {
        PyObject *r = PySequence_Fast_GET_ITEM(seq, k);
        if (!PyTuple_Check(r) || PyTuple_GET_SIZE(r) != 3) {
            PyErr_SetString(PyExc_TypeError, "responses: expected (x, disp, rot) tuples");
            goto done;
        }
        const Py_ssize_t shape[3] = {n, -1, 3};
        if (take_strided(PyTuple_GET_ITEM(r, 1), &views[2 * k], 3, shape, "disp") < 0) goto done;
        taken = 2 * k + 1;
        if (take_strided(PyTuple_GET_ITEM(r, 2), &views[2 * k + 1], 3, shape, "rot") < 0) goto done;
        taken = 2 * k + 2;
        const Py_ssize_t s = views[2 * k].view.shape[1];
        if (s < 1 || views[2 * k + 1].view.shape[1] != s || at[k] < 0 || at[k] + ns > s) {
            PyErr_SetString(PyExc_ValueError, "responses: sections out of range");
            goto done;
        }
    }
    {
        const double *axis = D(b[1]);
        double *td = D(b[2]), *tr = D(b[3]), *trot = D(b[4]), *sr = D(b[5]);
        for (Py_ssize_t i = 0; i < n; i++)
            for (Py_ssize_t k = 0; k < nl; k++) {
                const Buf *disp = &views[2 * k], *rot = &views[2 * k + 1];
                const Py_ssize_t last = disp->view.shape[1] - 1;
                double *d = td + 3 * (i * nl + k), *r = tr + 3 * (i * nl + k);
                for (int c = 0; c < 3; c++) {
                    d[c] = at3(disp, i, last, c);
                    r[c] = at3(rot, i, last, c);
                }
                const double *a = axis + 3 * k;
                trot[i * nl + k] = ((r[0] * a[0] + r[1] * a[1]) + r[2] * a[2]) + 0.0;
                for (Py_ssize_t j = 0; j < ns; j++)
                    for (int c = 0; c < 3; c++)
                        sr[((i * nl + k) * ns + j) * 3 + c] = at3(rot, i, at[k] + j, c);
            }
    }
    Py_INCREF(Py_None);
    result = Py_None;
done:
    if (views) {
        release(views, (int)taken);
        PyMem_Free(views);
    }
    Py_XDECREF(seq);
    release(b, 6);
    return result;
}

/* -- module ------------------------------------------------------------------------- */

static PyMethodDef methods[] = {
    {"external", (PyCFunction)(void (*)(void))external, METH_FASTCALL,
     "external(oMi, index, values, fext): the load case's "
     "external wrenches on each joint's body, written into fext."},
    {"loads", (PyCFunction)(void (*)(void))loads, METH_FASTCALL,
     "loads(liMi, oMi, wrench, spans, force, direction, held, index, values, inputs, "
     "block): every link's load inputs "
     "and the packed loads of those of fixed geometry, written into the last two."},
    {"responses", (PyCFunction)(void (*)(void))responses, METH_FASTCALL,
     "responses(u, plan, values, disp, rot, x): the responses of links of "
     "fixed geometry to their packed loads, written into the last three."},
    {"euler", (PyCFunction)(void (*)(void))euler, METH_FASTCALL,
     "euler(ei, critical, loads, out): each link's compression over its Euler load."},
    {"euler_block", (PyCFunction)(void (*)(void))euler_block, METH_FASTCALL,
     "euler_block(ei, critical, block, table, out): euler() of loads packed in a block."},
    {"tips", (PyCFunction)(void (*)(void))tips, METH_FASTCALL,
     "tips(responses, sensor_at, axis, tip_disp, tip_rotvec, tip_rotation, sensor_rot): "
     "what a state reads of the links' responses."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "boomkit._loads",
    "The flexible links' loads and responses (see boomkit/_loads.c).", -1, methods,
    NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__loads(void) { return boomkit_module(&module); }
