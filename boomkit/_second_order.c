/* The second-order iteration's per-iteration sums, for n poses at once (boomkit.theories
 * second_order, beam_column and iterates call these; their docstrings give the formulas).
 *
 * bend: a link's beam-column response added to its first-order one, shortened;
 * displaced: the displaced weight and point loads of a link as a moment at its joint;
 * couples: the beam-column moment as couples at a link's nodes, for what reads the loads;
 * nodes: a link's point loads with the theory's nodes (zero forces, couples) after them;
 * judge: one step of the iteration judged (the moves, the contraction, converged);
 * probe_step: one step of the buckling probe's disturbances (their growth, which go on);
 * anderson: Anderson's next iterate of each pose from its last few.
 *
 * Arrays a theory passes as views (responses, loads) are read with any strides; the
 * constants and outputs are C-contiguous. Poses are looped outermost: one pose and a
 * batch are the same code and the same bits.
 */
#include "_kernels.h"

static int index_arg(PyObject *obj, Py_ssize_t *out, const char *name) {
    *out = PyLong_AsSsize_t(obj);
    if (*out == -1 && PyErr_Occurred()) {
        PyErr_Clear();
        PyErr_Format(PyExc_TypeError, "%s: expected an int", name);
        return -1;
    }
    if (*out < 0) {
        PyErr_Format(PyExc_ValueError, "%s: expected a non-negative int", name);
        return -1;
    }
    return 0;
}

#define NODES 8
/* Poses per block of the beam-column sums. */
#define BLOCK 8

/* -- the shortening ----------------------------------------------------------------- */

/* How far W sections move back along the span [m], into back (W): 1/2 L int_0^f
 * (v'^2 + w'^2) of the slopes sv = v', sw = w' at the 8 Gauss nodes. A fixed-geometry
 * link (values not NULL): Gauss quadrature on [0, f] of each section through values
 * (8, W 8), the map of the node slopes to its nodes' slopes, and weights (W 8), f W_j.
 * A moving one: the slopes' polynomials (fit @ the node values, coefficients c_p)
 * integrated in closed form, sum_pq f^(p+q+1)/(p+q+1) (c_p c_q), f = fw (its powers
 * by repeated products). */
static void shorten(const double *sv, const double *sw, double Li, const double *fw,
                    Py_ssize_t W, const double *values, const double *weights,
                    const double *fit, double *back) {
    if (values) {
        for (Py_ssize_t w = 0; w < W; w++) {
            double qv = 0.0, qw = 0.0;
            for (int j = 0; j < NODES; j++) {
                const Py_ssize_t col = NODES * w + j;
                double av = 0.0, aw = 0.0;
                for (int mm = 0; mm < NODES; mm++) {
                    av += sv[mm] * values[mm * NODES * W + col];
                    aw += sw[mm] * values[mm * NODES * W + col];
                }
                qv += av * av * weights[col];
                qw += aw * aw * weights[col];
            }
            back[w] = 0.5 * Li * (qv + qw);
        }
        return;
    }
    double cv[NODES], cw[NODES], prod[NODES * NODES];
    for (int p = 0; p < NODES; p++) {
        double a = 0.0, c = 0.0;
        for (int j = 0; j < NODES; j++) {
            a += sv[j] * fit[NODES * p + j];
            c += sw[j] * fit[NODES * p + j];
        }
        cv[p] = a;
        cw[p] = c;
    }
    for (int p = 0; p < NODES; p++)
        for (int q = 0; q < NODES; q++) prod[NODES * p + q] = cv[p] * cv[q] + cw[p] * cw[q];
    for (Py_ssize_t w = 0; w < W; w++) {
        /* f^e by repeated products (no pow: a few ulps apart, a tenth of the time). */
        double power[2 * NODES];
        power[0] = 1.0;
        for (int e = 1; e < 2 * NODES; e++) power[e] = power[e - 1] * fw[w];
        double sum = 0.0;
        for (int p = 0; p < NODES; p++)
            for (int q = 0; q < NODES; q++) {
                const double e = (double)(p + q + 1);
                sum += power[p + q + 1] / e * prod[NODES * p + q];
            }
        back[w] = 0.5 * Li * sum;
    }
}

/* shortening(rot, g0, L, x, fit, wanted, values, weights, out)
 *
 * The shortening (shorten) of a link's sections wanted (W,) int64, from its rotations
 * rot (n, S, 3) [rad] (nodes at g0 … g0 + 7), its span L (n,) and sections x (n, S) [m];
 * fit, values, weights as bend takes them. Written: out (n, S) at the wanted sections
 * (the others left as they are). */
static PyObject *shortening(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 9) {
        PyErr_SetString(PyExc_TypeError, "shortening takes 9 arguments");
        return NULL;
    }
    Buf v[3];
    Buf b[5];
    memset(v, 0, sizeof v);
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    double *work = NULL;
    Py_ssize_t g0;
    if (index_arg(args[1], &g0, "g0") < 0) return NULL;
    if (take(args[8], &b[4], 0, 1, -1, "out") < 0) goto done;
    if (b[4].view.ndim != 2) {
        PyErr_SetString(PyExc_ValueError, "out: expected (n, s)");
        goto done;
    }
    const Py_ssize_t n = b[4].view.shape[0], s = b[4].view.shape[1];
    const Py_ssize_t ns3[3] = {n, s, 3}, n1[1] = {n}, nx[2] = {n, s};
    if (take_strided(args[0], &v[0], 3, ns3, "rot") < 0 ||
        take_strided(args[2], &v[1], 1, n1, "L") < 0 ||
        take_strided(args[3], &v[2], 2, nx, "x") < 0 ||
        take(args[4], &b[0], 0, 0, NODES * NODES, "fit") < 0 ||
        take(args[5], &b[1], 1, 0, -1, "wanted") < 0 ||
        take(args[6], &b[2], 0, 0, -1, "values") < 0)
        goto done;
    const Py_ssize_t W = ITEMS(b[1]);
    const long long *wanted = L(b[1]);
    const int fixed = ITEMS(b[2]) > 0;
    if (g0 + NODES > s) {
        PyErr_SetString(PyExc_ValueError, "g0: the nodes beyond the sections");
        goto done;
    }
    for (Py_ssize_t w = 0; w < W; w++)
        if (wanted[w] < 0 || wanted[w] >= s) {
            PyErr_SetString(PyExc_ValueError, "wanted: a section out of range");
            goto done;
        }
    if ((fixed && ITEMS(b[2]) != NODES * NODES * W) ||
        take(args[7], &b[3], 0, 0, fixed ? NODES * W : 0, "weights") < 0) {
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "values: expected (8, W 8)");
        goto done;
    }
    if (!(work = PyMem_Malloc(sizeof(double) * (2 * W + 1)))) {
        PyErr_NoMemory();
        goto done;
    }
    const double *fit = D(b[0]), *values = D(b[2]), *weights = D(b[3]);
    double *out = D(b[4]);
    Py_BEGIN_ALLOW_THREADS
    double *fw = work, *back = work + W;
    for (Py_ssize_t i = 0; i < n; i++) {
        double sv[NODES], sw[NODES];
        for (int j = 0; j < NODES; j++) {
            sv[j] = at3(&v[0], i, g0 + j, 2);
            sw[j] = -at3(&v[0], i, g0 + j, 1);
        }
        const double Li = at3(&v[1], i, 0, 0);
        for (Py_ssize_t w = 0; w < W; w++) fw[w] = at3(&v[2], i, wanted[w], 0) / Li;
        shorten(sv, sw, Li, fw, W, fixed ? values : NULL, weights, fit, back);
        for (Py_ssize_t w = 0; w < W; w++) out[i * s + wanted[w]] = back[w];
    }
    Py_END_ALLOW_THREADS
    Py_INCREF(Py_None);
    result = Py_None;
done:
    PyMem_Free(work);
    release(v, 3);
    release(b, 5);
    return result;
}

/* acc[b] = sum over the terms t and powers p of row[t stride + p] pc[(t 8 + p) BLOCK + b],
 * in that order for every b: a block of poses sharing one map (each pose's sum the one
 * it has alone). Vectorised across the block: lanes of the same IEEE products and sums
 * (no contraction: -ffp-contract=off), so the AVX2 build, where the CPU has it, gives
 * the bits of the SSE2 one. */
#define BLOCK_ROW3_BODY_N(NB)                                                                \
    double a0[NB], a1[NB], a2[NB];                                             \
    for (int b = 0; b < NB; b++) a0[b] = a1[b] = a2[b] = 0.0;                        \
    for (Py_ssize_t t = 0; t < m; t++) {                                                \
        const double *rt = row + t * stride;                                            \
        const Py_ssize_t at = t * NODES * NB;                                        \
        for (int p = 0; p < NODES; p++) {                                               \
            const double e = rt[p];                                                     \
            const Py_ssize_t o = at + p * NB;                                        \
            for (int b = 0; b < NB; b++) {                                           \
                a0[b] += e * pc0[o + b];                                                \
                a1[b] += e * pc1[o + b];                                                \
                a2[b] += e * pc2[o + b];                                                \
            }                                                                           \
        }                                                                               \
    }                                                                                   \
    for (int b = 0; b < NB; b++) {                                                   \
        acc[b] = a0[b];                                                                 \
        acc[NB + b] = a1[b];                                                         \
        acc[2 * NB + b] = a2[b];                                                     \
    }

#define BLOCK_ROW3_BODY BLOCK_ROW3_BODY_N(BLOCK)

#define BLOCK_ROW_BODY                                                                  \
    double a[BLOCK];                                                                    \
    for (int b = 0; b < BLOCK; b++) a[b] = 0.0;                                         \
    for (Py_ssize_t t = 0; t < m; t++) {                                                \
        const double *rt = row + t * stride, *pt = pc + t * NODES * BLOCK;              \
        for (int p = 0; p < NODES; p++) {                                               \
            const double e = rt[p];                                                     \
            for (int b = 0; b < BLOCK; b++) a[b] += e * pt[p * BLOCK + b];              \
        }                                                                               \
    }                                                                                   \
    for (int b = 0; b < BLOCK; b++) acc[b] = a[b];

/* block_row of one map row for the three components at once (pc0, pc1, pc2 their
 * pairs; acc (3 BLOCK)): each sum in the same order as block_row's. */
__attribute__((optimize("tree-vectorize"))) static void block_row3_sse2(
    const double *restrict row, Py_ssize_t stride, const double *restrict pc0,
    const double *restrict pc1, const double *restrict pc2, Py_ssize_t m,
    double *restrict acc) {
    BLOCK_ROW3_BODY
}

__attribute__((optimize("tree-vectorize"))) static void block_row_sse2(
    const double *restrict row, Py_ssize_t stride, const double *restrict pc, Py_ssize_t m,
    double *restrict acc) {
    BLOCK_ROW_BODY
}

/* block_row3 of a block of 2 or 4 poses (the last of a batch, or a pose and its
 * disturbed state): the same sums in the same order, in fewer lanes. */
__attribute__((optimize("tree-vectorize"))) static void block_row3_2(
    const double *restrict row, Py_ssize_t stride, const double *restrict pc0,
    const double *restrict pc1, const double *restrict pc2, Py_ssize_t m,
    double *restrict acc) {
    BLOCK_ROW3_BODY_N(2)
}

__attribute__((optimize("tree-vectorize"))) static void block_row3_4_sse2(
    const double *restrict row, Py_ssize_t stride, const double *restrict pc0,
    const double *restrict pc1, const double *restrict pc2, Py_ssize_t m,
    double *restrict acc) {
    BLOCK_ROW3_BODY_N(4)
}

#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
__attribute__((optimize("tree-vectorize"), target("avx2"))) static void block_row_avx2(
    const double *restrict row, Py_ssize_t stride, const double *restrict pc, Py_ssize_t m,
    double *restrict acc) {
    BLOCK_ROW_BODY
}
__attribute__((optimize("tree-vectorize"), target("avx2"))) static void block_row3_avx2(
    const double *restrict row, Py_ssize_t stride, const double *restrict pc0,
    const double *restrict pc1, const double *restrict pc2, Py_ssize_t m,
    double *restrict acc) {
    BLOCK_ROW3_BODY
}
__attribute__((optimize("tree-vectorize"), target("avx2"))) static void block_row3_4_avx2(
    const double *restrict row, Py_ssize_t stride, const double *restrict pc0,
    const double *restrict pc1, const double *restrict pc2, Py_ssize_t m,
    double *restrict acc) {
    BLOCK_ROW3_BODY_N(4)
}
#define HAVE_AVX2_CLONE 1
/* Whether the CPU has AVX2, read once when the module is imported. */
static int avx2 = 0;
#endif

static void block_row(const double *row, Py_ssize_t stride, const double *pc, Py_ssize_t m,
                      double *acc) {
#ifdef HAVE_AVX2_CLONE
    if (avx2) {
        block_row_avx2(row, stride, pc, m, acc);
        return;
    }
#endif
    block_row_sse2(row, stride, pc, m, acc);
}

/* block_row3 of a block of `lanes` poses (2, 4 or BLOCK; acc (3 lanes)). */
static void block_row3(const double *row, Py_ssize_t stride, const double *pc0,
                       const double *pc1, const double *pc2, Py_ssize_t m, Py_ssize_t lanes,
                       double *acc) {
    if (lanes == 2) {
        block_row3_2(row, stride, pc0, pc1, pc2, m, acc);
        return;
    }
#ifdef HAVE_AVX2_CLONE
    if (avx2) {
        if (lanes == 4)
            block_row3_4_avx2(row, stride, pc0, pc1, pc2, m, acc);
        else
            block_row3_avx2(row, stride, pc0, pc1, pc2, m, acc);
        return;
    }
#endif
    if (lanes == 4)
        block_row3_4_sse2(row, stride, pc0, pc1, pc2, m, acc);
    else
        block_row3_sse2(row, stride, pc0, pc1, pc2, m, acc);
}

/* -- the beam-column response ------------------------------------------------------- */

/* bend(rot_d, g0, L, q_root, q_tip, forces, loaded, ramps, where, stiff, fit, base_disp,
 *      base_rot, x, wanted, values, weights, disp, rot)
 *
 * rot_d (n, S, 3): the rotations of the deflection the loads act through, its Gauss
 * nodes the sections g0 … g0 + 7 (g0 None: rot_d is (n, 8, 3), the slope polynomial
 * itself, beam_column.slope_polynomial's); L (n,) the span [m]; q_root, q_tip (n, 3) [N/m];
 * forces (n, K, 3) [N], the first `loaded` displaced; ramps (n, r, 3) [N/m^2] (r = 0
 * but with a tapered map); where: the map of beam_column.basis, (1, R, 8) for all poses
 * or (n, 1, R, 8) per pose, or of tapered_basis, (3, R, 8) or (n, 3, R, 8), R = m 2 s,
 * m = 3 + loaded + r; stiff (3,): GJ, EI_lateral, EI with a one-map basis (inf: rigid,
 * no response), 1 with a tapered one (the compliance is inside); fit (8, 8): GAUSS_FIT;
 * base_disp, base_rot (n, s, 3): first order's response, added; x (n, s) the sections
 * [m]. Shortened (wanted (W,) int64 the sections, none: not shortened): values (8, W 8)
 * and weights (W 8) the fixed-geometry link's map of the node slopes to its sections'
 * quadrature nodes and their weights, or empty for a link whose geometry moves (the
 * polynomial integrated in closed form). Written: disp, rot (n, s, 3). */
static PyObject *bend(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 19) {
        PyErr_SetString(PyExc_TypeError, "bend takes 19 arguments");
        return NULL;
    }
    Buf v[9];
    Buf b[8];
    memset(v, 0, sizeof v);
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    double *work = NULL;
    Py_ssize_t g0 = 0, loaded;
    const int given = args[1] == Py_None; /* rot_d is the slope polynomial itself */
    if ((!given && index_arg(args[1], &g0, "g0") < 0) ||
        index_arg(args[6], &loaded, "loaded") < 0)
        return NULL;
    if (take(args[17], &b[5], 0, 1, -1, "disp") < 0) goto done;
    if (b[5].view.ndim != 3 || b[5].view.shape[2] != 3) {
        PyErr_SetString(PyExc_ValueError, "disp: expected (n, s, 3)");
        goto done;
    }
    const Py_ssize_t n = b[5].view.shape[0], s = b[5].view.shape[1];
    const Py_ssize_t ns3[3] = {n, s, 3}, n3[2] = {n, 3}, n1[1] = {n}, nx[2] = {n, s};
    const Py_ssize_t rs[3] = {n, -1, 3};
    if (take(args[18], &b[6], 0, 1, n * s * 3, "rot") < 0 ||
        take_strided(args[0], &v[0], 3, rs, "rot_d") < 0 ||
        take_strided(args[2], &v[1], 1, n1, "L") < 0 ||
        take_strided(args[3], &v[2], 2, n3, "q_root") < 0 ||
        take_strided(args[4], &v[3], 2, n3, "q_tip") < 0 ||
        take_strided(args[5], &v[4], 3, rs, "forces") < 0 ||
        take_strided(args[7], &v[5], 3, rs, "ramps") < 0 ||
        take_strided(args[11], &v[6], 3, ns3, "base_disp") < 0 ||
        take_strided(args[12], &v[7], 3, ns3, "base_rot") < 0 ||
        take_strided(args[13], &v[8], 2, nx, "x") < 0)
        goto done;
    if (g0 + NODES > v[0].view.shape[1]) {
        PyErr_SetString(PyExc_ValueError, "g0: the nodes beyond rot_d's sections");
        goto done;
    }
    if (loaded > v[4].view.shape[1]) {
        PyErr_SetString(PyExc_ValueError, "loaded: more than the forces");
        goto done;
    }
    const Py_ssize_t nr = v[5].view.shape[1], m = 3 + loaded + nr, R = 2 * s * m;
    if (take(args[8], &b[0], 0, 0, -1, "where") < 0 ||
        take(args[9], &b[1], 0, 0, 3, "stiff") < 0 ||
        take(args[10], &b[2], 0, 0, NODES * NODES, "fit") < 0 ||
        take(args[14], &b[3], 1, 0, -1, "wanted") < 0)
        goto done;
    const int nd = b[0].view.ndim;
    const int per_pose = nd == 4;
    const Py_ssize_t maps = (nd == 3 || nd == 4) ? b[0].view.shape[nd - 3] : 0;
    if ((maps != 1 && maps != 3) || b[0].view.shape[nd - 2] != R ||
        b[0].view.shape[nd - 1] != NODES || (per_pose && b[0].view.shape[0] != n)) {
        PyErr_SetString(PyExc_ValueError,
                        "where: expected (1 or 3, R, 8) or (n, 1 or 3, R, 8), R = 2 s (3 + "
                        "loaded + ramps)");
        goto done;
    }
    const Py_ssize_t W = ITEMS(b[3]);
    const long long *wanted = L(b[3]);
    for (Py_ssize_t w = 0; w < W; w++)
        if (wanted[w] < 0 || wanted[w] >= s) {
            PyErr_SetString(PyExc_ValueError, "wanted: a section out of range");
            goto done;
        }
    if (W && g0 + NODES > s) {
        PyErr_SetString(PyExc_ValueError, "g0: the shortening's nodes beyond the sections");
        goto done;
    }
    if (take(args[15], &b[4], 0, 0, -1, "values") < 0) goto done;
    const int fixed = ITEMS(b[4]) > 0;
    if (fixed && ITEMS(b[4]) != NODES * NODES * W) {
        PyErr_SetString(PyExc_ValueError, "values: expected (8, wanted 8)");
        goto done;
    }
    if (take(args[16], &b[7], 0, 0, fixed ? NODES * W : 0, "weights") < 0) goto done;
    const double *weights = D(b[7]);
    /* Poses in blocks sharing one map: each output row's sums run over the block's
     * poses at once (the same order for every pose, whatever the block). */
    const Py_ssize_t most = per_pose ? 1 : BLOCK, tp = m * NODES;
    if (!(work = PyMem_Malloc(sizeof(double) * (3 * tp * most + 3 * 2 * s * most + 3 * m +
                                                 2 * W + most + 1)))) {
        PyErr_NoMemory();
        goto done;
    }
    const double *where = D(b[0]), *stiff = D(b[1]), *fit = D(b[2]), *values = D(b[4]);
    double *disp = D(b[5]), *rot = D(b[6]);
    const int twisted = isfinite(stiff[0]), lateral = isfinite(stiff[1]),
              luffing = isfinite(stiff[2]);
    Py_BEGIN_ALLOW_THREADS
    double *paired = work, *sums = paired + 3 * tp * most, *terms = sums + 3 * 2 * s * most;
    double *fw = terms + 3 * m, *back = fw + W, *span = back + W;
    for (Py_ssize_t i0 = 0; i0 < n; i0 += most) {
        const Py_ssize_t nb = n - i0 < most ? n - i0 : most;
        /* The lanes of this block: fewer for a short one with one map (the same sums). */
        const Py_ssize_t B = most == 1 || maps != 1 ? most : nb <= 2 ? 2 : nb <= 4 ? 4 : BLOCK;
        if (nb < B) memset(paired, 0, sizeof(double) * 3 * tp * B); /* lanes unused */
        for (Py_ssize_t bb = 0; bb < nb; bb++) {
            const Py_ssize_t i = i0 + bb;
            /* The slope u' = (0, v', w') in powers of the span fraction: fit @ node
             * values. */
            double cy[NODES], cz[NODES];
            for (int p = 0; p < NODES && given; p++) {
                cy[p] = at3(&v[0], i, p, 1);
                cz[p] = at3(&v[0], i, p, 2);
            }
            for (int p = 0; p < NODES && !given; p++) {
                double sy = 0.0, sz = 0.0;
                for (int j = 0; j < NODES; j++) {
                    sy += fit[NODES * p + j] * at3(&v[0], i, g0 + j, 2);
                    sz += fit[NODES * p + j] * -at3(&v[0], i, g0 + j, 1);
                }
                cy[p] = sy;
                cz[p] = sz;
            }
            /* The load terms: L^2 d_j of the distributed resultant, L F, L^3 c of a
             * ramp. */
            const double Li = at3(&v[1], i, 0, 0), L2 = Li * Li, L3 = L2 * Li;
            span[bb] = Li;
            for (int c = 0; c < 3; c++) {
                const double q0 = at3(&v[2], i, c, 0), dq = at3(&v[3], i, c, 0) - q0;
                terms[c] = L2 * (q0 + dq / 2.0);
                terms[3 + c] = L2 * -q0;
                terms[6 + c] = L2 * (-dq / 2.0);
                for (Py_ssize_t k = 0; k < loaded; k++)
                    terms[3 * (3 + k) + c] = Li * at3(&v[4], i, k, c);
                for (Py_ssize_t k = 0; k < nr; k++)
                    terms[3 * (3 + loaded + k) + c] = L3 * at3(&v[5], i, k, c);
            }
            /* a x w = (a_y w_z - a_z w_y, a_z w_x, -a_y w_x), a = map @ coef: the slope's
             * coefficients paired with each term, for the twist, the lateral and the
             * luffing bending (the last negated below). */
            for (Py_ssize_t t = 0; t < m; t++) {
                const double wx = terms[3 * t], wy = terms[3 * t + 1], wz = terms[3 * t + 2];
                for (int p = 0; p < NODES; p++) {
                    const Py_ssize_t at = (t * NODES + p) * B + bb;
                    paired[at] = wz * cy[p] - wy * cz[p];
                    paired[tp * B + at] = wx * cz[p];
                    paired[2 * tp * B + at] = wx * cy[p];
                }
            }
        }
        /* I1 then I2 of each component (rows r of 2 s): the map's row times the pairs,
         * the twist through map 0, the lateral bending map 1, the luffing map 2 (one map:
         * all three). */
        const double *base = where + (per_pose ? i0 * maps * R * NODES : 0);
        if (maps == 1 && B > 1) {
            /* One map for the three components: read once. */
            for (Py_ssize_t r = 0; r < 2 * s; r++) {
                double acc[3 * BLOCK];
                block_row3(base + r * NODES, 2 * s * NODES, paired, paired + tp * B,
                           paired + 2 * tp * B, m, B, acc);
                for (int comp = 0; comp < 3; comp++)
                    for (Py_ssize_t bb = 0; bb < nb; bb++)
                        sums[(comp * B + bb) * 2 * s + r] =
                            comp == 2 ? -acc[comp * B + bb] : acc[comp * B + bb];
            }
        }
        for (int comp = 0; comp < 3 && !(maps == 1 && B > 1); comp++) {
            const double *map = base + (maps == 1 ? 0 : comp) * R * NODES;
            const double *pc = paired + comp * tp * B;
            for (Py_ssize_t r = 0; r < 2 * s; r++) {
                double acc[BLOCK] = {0.0};
                if (B == BLOCK)
                    block_row(map + r * NODES, 2 * s * NODES, pc, m, acc);
                else
                    for (Py_ssize_t t = 0; t < m; t++) {
                        const double *row = map + (t * 2 * s + r) * NODES;
                        for (int p = 0; p < NODES; p++) acc[0] += row[p] * pc[t * NODES + p];
                    }
                for (Py_ssize_t bb = 0; bb < nb; bb++)
                    sums[(comp * B + bb) * 2 * s + r] = comp == 2 ? -acc[bb] : acc[bb];
            }
        }
        for (Py_ssize_t bb = 0; bb < nb; bb++) {
        const Py_ssize_t i = i0 + bb;
        const double Li = span[bb], L2 = Li * Li;
        const double *tw = sums + bb * 2 * s, *by = sums + (B + bb) * 2 * s,
                     *bz = sums + (2 * B + bb) * 2 * s;
        double *di = disp + 3 * s * i, *ri = rot + 3 * s * i;
        for (Py_ssize_t q = 0; q < s; q++) {
            double bc_r[3] = {0.0, 0.0, 0.0}, bc_d[3] = {0.0, 0.0, 0.0};
            if (twisted) bc_r[0] = Li * tw[q] / stiff[0];
            if (lateral) {
                bc_r[1] = Li * by[q] / stiff[1];
                bc_d[2] = -(L2 * by[s + q] / stiff[1]);
            }
            if (luffing) {
                bc_r[2] = Li * bz[q] / stiff[2];
                bc_d[1] = L2 * bz[s + q] / stiff[2];
            }
            for (int c = 0; c < 3; c++) {
                di[3 * q + c] = bc_d[c] + at3(&v[6], i, q, c);
                ri[3 * q + c] = bc_r[c] + at3(&v[7], i, q, c);
            }
        }
        if (!W) continue;
        /* The shortening 1/2 int_0^x (v'^2 + w'^2), of the new slopes at the nodes. */
        double sv[NODES], sw[NODES];
        for (int j = 0; j < NODES; j++) {
            sv[j] = ri[3 * (g0 + j) + 2];
            sw[j] = -ri[3 * (g0 + j) + 1];
        }
        for (Py_ssize_t w = 0; w < W; w++) fw[w] = at3(&v[8], i, wanted[w], 0) / Li;
        shorten(sv, sw, Li, fw, W, fixed ? values : NULL, weights, fit, back);
        for (Py_ssize_t w = 0; w < W; w++) di[3 * wanted[w]] -= back[w];
        }
    }
    Py_END_ALLOW_THREADS
    Py_INCREF(Py_None);
    result = Py_None;
done:
    PyMem_Free(work);
    release(v, 9);
    release(b, 8);
    return result;
}

/* -- the displaced weight ----------------------------------------------------------- */

/* displaced(disp, g0, L, q_root, q_tip, ramps, ramp_positions, forces, first, points,
 *           nodes, weights, jRb, joint, extra)
 *
 * disp (n, S, 3): a link's deflection [m], its Gauss nodes the sections g0 … g0 + 7 and
 * its point loads' sections the `points` after them; L (n,); q_root, q_tip (n, 3)
 * [N/m]; ramps (n, r, 3) [N/m^2] from ramp_positions (n, r) [m]; forces (n, K, 3) [N],
 * the point loads those from `first` on; nodes, weights (8,): GAUSS_F, GAUSS_W; jRb
 * (3, 3) the beam frame in the joint's. Written: extra[:, joint, 3:] (extra (n, nj, 6))
 * = jRb (sum_j W_j L u(x_j) x q(x_j) + sum_a u_a x F_a), the moment of the displaced
 * loads about the joint [N m]. With rows (n,) int64 (a 16th argument, or None), pose i's
 * loads (q_root … forces, of any rows) are their row rows[i]. */
static PyObject *displaced(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 15 && nargs != 16) {
        PyErr_SetString(PyExc_TypeError, "displaced takes 15 or 16 arguments");
        return NULL;
    }
    Buf v[7];
    Buf b[5];
    memset(v, 0, sizeof v);
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    Py_ssize_t g0, first, points, joint;
    if (index_arg(args[1], &g0, "g0") < 0 || index_arg(args[8], &first, "first") < 0 ||
        index_arg(args[9], &points, "points") < 0 || index_arg(args[13], &joint, "joint") < 0)
        return NULL;
    if (take(args[14], &b[3], 0, 1, -1, "extra") < 0) goto done;
    if (b[3].view.ndim != 3 || b[3].view.shape[2] != 6 || joint >= b[3].view.shape[1]) {
        PyErr_SetString(PyExc_ValueError, "extra: expected (n, joints, 6), joint in range");
        goto done;
    }
    const Py_ssize_t n = b[3].view.shape[0], nj = b[3].view.shape[1];
    /* The loads of pose i at their row rows[i] (given), else i. */
    const int indexed = nargs == 16 && args[15] != Py_None;
    if (indexed && take(args[15], &b[4], 1, 0, n, "rows") < 0) goto done;
    const Py_ssize_t rows_n = indexed ? -1 : n;
    const Py_ssize_t rs[3] = {n, -1, 3}, n1[1] = {n};
    const Py_ssize_t ls[3] = {rows_n, -1, 3}, l3[2] = {rows_n, 3}, lr2[2] = {rows_n, -1};
    if (take_strided(args[0], &v[0], 3, rs, "disp") < 0 ||
        take_strided(args[2], &v[1], 1, n1, "L") < 0 ||
        take_strided(args[3], &v[2], 2, l3, "q_root") < 0 ||
        take_strided(args[4], &v[3], 2, l3, "q_tip") < 0 ||
        take_strided(args[5], &v[4], 3, ls, "ramps") < 0 ||
        take_strided(args[6], &v[5], 2, lr2, "ramp_positions") < 0 ||
        take_strided(args[7], &v[6], 3, ls, "forces") < 0 ||
        take(args[10], &b[0], 0, 0, NODES, "nodes") < 0 ||
        take(args[11], &b[1], 0, 0, NODES, "weights") < 0 ||
        take(args[12], &b[2], 0, 0, 9, "jRb") < 0)
        goto done;
    const Py_ssize_t nr = v[4].view.shape[1];
    if (v[5].view.shape[1] != nr) {
        PyErr_SetString(PyExc_ValueError, "ramp_positions: one per ramp");
        goto done;
    }
    if (g0 + NODES + points > v[0].view.shape[1] || first + points > v[6].view.shape[1]) {
        PyErr_SetString(PyExc_ValueError, "g0, first, points: beyond the sections or forces");
        goto done;
    }
    const long long *rows = indexed ? L(b[4]) : NULL;
    const Py_ssize_t m = v[2].view.shape[0];
    for (int a = 3; a < 7; a++)
        if (v[a].view.shape[0] != m) {
            PyErr_SetString(PyExc_ValueError, "the loads: as many rows each");
            goto done;
        }
    for (Py_ssize_t i = 0; i < n && rows; i++)
        if (rows[i] < 0 || rows[i] >= m) {
            PyErr_SetString(PyExc_ValueError, "rows: a row beyond the loads");
            goto done;
        }
    const double *F = D(b[0]), *Wt = D(b[1]), *jRb = D(b[2]);
    double *extra = D(b[3]);
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < n; i++) {
        const double Li = at3(&v[1], i, 0, 0);
        const Py_ssize_t l = rows ? rows[i] : i; /* the loads' row */
        double moment[3] = {0.0, 0.0, 0.0};
        for (int j = 0; j < NODES; j++) {
            const double x = Li * F[j], f = x / Li;
            double u[3], q[3], c[3];
            for (int k = 0; k < 3; k++) {
                const double q0 = at3(&v[2], l, k, 0);
                q[k] = q0 + (at3(&v[3], l, k, 0) - q0) * f;
                u[k] = at3(&v[0], i, g0 + j, k);
            }
            for (Py_ssize_t r = 0; r < nr; r++) {
                const double lever = fmax(x - at3(&v[5], l, r, 0), 0.0);
                for (int k = 0; k < 3; k++) q[k] += lever * at3(&v[4], l, r, k);
            }
            cross3(u, q, c);
            const double w = Wt[j] * Li;
            for (int k = 0; k < 3; k++) moment[k] += w * c[k];
        }
        for (Py_ssize_t a = 0; a < points; a++) {
            double u[3], f[3], c[3];
            for (int k = 0; k < 3; k++) {
                u[k] = at3(&v[0], i, g0 + NODES + a, k);
                f[k] = at3(&v[6], l, first + a, k);
            }
            cross3(u, f, c);
            for (int k = 0; k < 3; k++) moment[k] += c[k];
        }
        double *e = extra + 6 * (i * nj + joint) + 3;
        for (int r = 0; r < 3; r++)
            e[r] = (jRb[3 * r] * moment[0] + jRb[3 * r + 1] * moment[1]) +
                   jRb[3 * r + 2] * moment[2];
    }
    Py_END_ALLOW_THREADS
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(v, 7);
    release(b, 5);
    return result;
}

/* -- the beam-column couples ------------------------------------------------------- */

/* couples(rot, g0, L, length, q_root, q_tip, ramps, ramp_positions, forces, positions,
 *         nodes, weights, moments)
 *
 * The beam-column moment as point couples at a link's Gauss nodes x_j = L nodes_j:
 * W_j L u'(x_j) x V(x_j), u' = (0, v', w') = (0, rot_z, -rot_y) of rot (n, S, 3) at the
 * sections g0 … g0 + 7, V(x) the resultant of the loads beyond x: q_root (L - x) +
 * (q_tip - q_root)(L^2 - x^2)/(2 L) (L its loads' length (n,)), each ramp c (n, r, 3)
 * from r (n, r) its c ((L - r)^2 - max(x - r, 0)^2)/2, and every point force (n, K, 3)
 * whose position (n, K) is beyond x. L (n,) is the span the nodes sit on. Written: the
 * last 8 of moments (n, K, 3). */
static PyObject *couples(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 13) {
        PyErr_SetString(PyExc_TypeError, "couples takes 13 arguments");
        return NULL;
    }
    Buf v[10];
    Buf b[3];
    memset(v, 0, sizeof v);
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    Py_ssize_t g0;
    if (index_arg(args[1], &g0, "g0") < 0) return NULL;
    if (take(args[12], &b[2], 0, 1, -1, "moments") < 0) goto done;
    if (b[2].view.ndim != 3 || b[2].view.shape[2] != 3 || b[2].view.shape[1] < NODES) {
        PyErr_SetString(PyExc_ValueError, "moments: expected (n, K >= 8, 3)");
        goto done;
    }
    const Py_ssize_t n = b[2].view.shape[0], K = b[2].view.shape[1];
    const Py_ssize_t rs[3] = {n, -1, 3}, n3[2] = {n, 3}, n1[1] = {n}, nr2[2] = {n, -1};
    const Py_ssize_t nk3[3] = {n, K, 3}, nk[2] = {n, K};
    if (take_strided(args[0], &v[0], 3, rs, "rot") < 0 ||
        take_strided(args[2], &v[1], 1, n1, "L") < 0 ||
        take_strided(args[3], &v[2], 1, n1, "length") < 0 ||
        take_strided(args[4], &v[3], 2, n3, "q_root") < 0 ||
        take_strided(args[5], &v[4], 2, n3, "q_tip") < 0 ||
        take_strided(args[6], &v[5], 3, rs, "ramps") < 0 ||
        take_strided(args[7], &v[6], 2, nr2, "ramp_positions") < 0 ||
        take_strided(args[8], &v[7], 3, nk3, "forces") < 0 ||
        take_strided(args[9], &v[8], 2, nk, "positions") < 0 ||
        take(args[10], &b[0], 0, 0, NODES, "nodes") < 0 ||
        take(args[11], &b[1], 0, 0, NODES, "weights") < 0)
        goto done;
    const Py_ssize_t nr = v[5].view.shape[1];
    if (v[6].view.shape[1] != nr) {
        PyErr_SetString(PyExc_ValueError, "ramp_positions: one per ramp");
        goto done;
    }
    if (g0 + NODES > v[0].view.shape[1]) {
        PyErr_SetString(PyExc_ValueError, "g0: the nodes beyond the sections");
        goto done;
    }
    const double *F = D(b[0]), *Wt = D(b[1]);
    double *moments = D(b[2]);
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < n; i++) {
        const double Li = at3(&v[1], i, 0, 0), ln = at3(&v[2], i, 0, 0);
        for (int j = 0; j < NODES; j++) {
            const double x = Li * F[j];
            double V[3], slope[3], c[3];
            for (int k = 0; k < 3; k++) {
                const double q0 = at3(&v[3], i, k, 0), dq = at3(&v[4], i, k, 0) - q0;
                V[k] = q0 * (ln - x) + dq * (ln * ln - x * x) / (2.0 * ln);
            }
            for (Py_ssize_t r = 0; r < nr; r++) {
                const double rp = at3(&v[6], i, r, 0), inner = fmax(x - rp, 0.0);
                const double share = ((ln - rp) * (ln - rp) - inner * inner) / 2.0;
                for (int k = 0; k < 3; k++) V[k] += share * at3(&v[5], i, r, k);
            }
            for (Py_ssize_t a = 0; a < K; a++)
                if (at3(&v[8], i, a, 0) > x)
                    for (int k = 0; k < 3; k++) V[k] += at3(&v[7], i, a, k);
            slope[0] = 0.0;
            slope[1] = at3(&v[0], i, g0 + j, 2);
            slope[2] = -at3(&v[0], i, g0 + j, 1);
            cross3(slope, V, c);
            const double w = Wt[j] * Li;
            double *out = moments + 3 * (i * K + K - NODES + j);
            for (int k = 0; k < 3; k++) out[k] = w * c[k];
        }
    }
    Py_END_ALLOW_THREADS
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(v, 10);
    release(b, 3);
    return result;
}

/* -- Anderson's mixing -------------------------------------------------------------- */

/* anderson(mapped, residual, d_mapped, d_residual, history, out)
 *
 * mapped, residual (n, D): G(x) and F = G(x) - x; d_mapped, d_residual (n, m, D) the
 * differences of successive G and F; history (n,) int64: the columns filled (0: a plain
 * step, out = G). Written: out (n, D) = G - dG gamma, gamma solving
 * (dF dF^T + (1e-10 tr + 1e-300) I) gamma = dF F by Gaussian elimination with partial
 * pivoting (LAPACK's gesv). */
static PyObject *anderson(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 6) {
        PyErr_SetString(PyExc_TypeError, "anderson takes 6 arguments");
        return NULL;
    }
    Buf b[6];
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    if (take(args[0], &b[0], 0, 0, -1, "mapped") < 0) goto done;
    if (b[0].view.ndim != 2) {
        PyErr_SetString(PyExc_ValueError, "mapped: expected (n, D)");
        goto done;
    }
    const Py_ssize_t n = b[0].view.shape[0], D = b[0].view.shape[1];
    if (take(args[2], &b[2], 0, 0, -1, "d_mapped") < 0) goto done;
    const Py_ssize_t m = (b[2].view.ndim == 3 && b[2].view.shape[0] == n &&
                          b[2].view.shape[2] == D)
                             ? b[2].view.shape[1]
                             : -1;
    if (m < 1 || m > 8) {
        PyErr_SetString(PyExc_ValueError, "d_mapped: expected (n, m, D), 1 <= m <= 8");
        goto done;
    }
    if (take(args[1], &b[1], 0, 0, n * D, "residual") < 0 ||
        take(args[3], &b[3], 0, 0, n * m * D, "d_residual") < 0 ||
        take(args[4], &b[4], 1, 0, n, "history") < 0 ||
        take(args[5], &b[5], 0, 1, n * D, "out") < 0)
        goto done;
    const double *G = D(b[0]), *F = D(b[1]), *dG = D(b[2]), *dF = D(b[3]);
    const long long *history = L(b[4]);
    double *out = D(b[5]);
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < n; i++) {
        const double *g = G + i * D, *f = F + i * D, *dg = dG + i * m * D, *df = dF + i * m * D;
        double *o = out + i * D;
        if (history[i] <= 0) {
            memcpy(o, g, sizeof(double) * D);
            continue;
        }
        double a[8][9], gamma[8];
        double trace = 0.0;
        for (Py_ssize_t r = 0; r < m; r++) {
            for (Py_ssize_t c = 0; c <= r; c++) {
                double sum = 0.0;
                for (Py_ssize_t d = 0; d < D; d++) sum += df[r * D + d] * df[c * D + d];
                a[r][c] = a[c][r] = sum;
            }
            double sum = 0.0;
            for (Py_ssize_t d = 0; d < D; d++) sum += df[r * D + d] * f[d];
            a[r][m] = sum;
            trace += a[r][r];
        }
        /* Regularised: nearly parallel differences give no large gamma, empty columns
         * none at all. */
        const double ridge = 1e-10 * trace + 1e-300;
        for (Py_ssize_t r = 0; r < m; r++) a[r][r] += ridge;
        for (Py_ssize_t c = 0; c < m; c++) {
            Py_ssize_t piv = c;
            for (Py_ssize_t r = c + 1; r < m; r++)
                if (fabs(a[r][c]) > fabs(a[piv][c])) piv = r;
            if (piv != c)
                for (Py_ssize_t k = 0; k <= m; k++) {
                    const double t = a[c][k];
                    a[c][k] = a[piv][k];
                    a[piv][k] = t;
                }
            for (Py_ssize_t r = c + 1; r < m; r++) {
                const double l = a[r][c] / a[c][c];
                for (Py_ssize_t k = c; k <= m; k++) a[r][k] -= l * a[c][k];
            }
        }
        for (Py_ssize_t r = m - 1; r >= 0; r--) {
            double sum = a[r][m];
            for (Py_ssize_t k = r + 1; k < m; k++) sum -= a[r][k] * gamma[k];
            gamma[r] = sum / a[r][r];
        }
        for (Py_ssize_t d = 0; d < D; d++) {
            double mix = 0.0;
            for (Py_ssize_t r = 0; r < m; r++) mix += gamma[r] * dg[r * D + d];
            o[d] = g[d] - mix;
        }
    }
    Py_END_ALLOW_THREADS
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(b, 6);
    return result;
}

/* -- the theory's nodes among a link's point loads --------------------------------- */

/* nodes(forces, moments, couples, positions, L, fractions, out_forces, out_moments,
 *       out_positions)
 *
 * A link's point loads with the theory's nodes after them: forces, moments (n, k, 3)
 * [N, N m] at positions (n, k) [m] (any strides); couples (n, m, 3) [N m] at the nodes,
 * or None (zero); L (n,) the span [m]; fractions (m,) the nodes' span fractions.
 * Written: out_forces, out_moments (n, k + m, 3), the k loads then zero forces and the
 * couples at the nodes; out_positions (n, k + m), the k positions then L f_j. */
static PyObject *nodes(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 9) {
        PyErr_SetString(PyExc_TypeError, "nodes takes 9 arguments");
        return NULL;
    }
    Buf v[5];
    Buf b[4];
    memset(v, 0, sizeof v);
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    const Py_ssize_t any3[3] = {-1, -1, 3};
    if (take_strided(args[0], &v[0], 3, any3, "forces") < 0) goto done;
    const Py_ssize_t n = v[0].view.shape[0], k = v[0].view.shape[1];
    const Py_ssize_t nk3[3] = {n, k, 3}, nk[2] = {n, k}, n1[1] = {n};
    if (take_strided(args[1], &v[1], 3, nk3, "moments") < 0 ||
        take_strided(args[3], &v[3], 2, nk, "positions") < 0 ||
        take_strided(args[4], &v[4], 1, n1, "L") < 0 ||
        take(args[5], &b[0], 0, 0, -1, "fractions") < 0)
        goto done;
    const Py_ssize_t m = ITEMS(b[0]);
    const int given = args[2] != Py_None;
    const Py_ssize_t nm3[3] = {n, m, 3};
    if (given && take_strided(args[2], &v[2], 3, nm3, "couples") < 0) goto done;
    if (take(args[6], &b[1], 0, 1, n * (k + m) * 3, "out_forces") < 0 ||
        take(args[7], &b[2], 0, 1, n * (k + m) * 3, "out_moments") < 0 ||
        take(args[8], &b[3], 0, 1, n * (k + m), "out_positions") < 0)
        goto done;
    const double *f = D(b[0]);
    double *of = D(b[1]), *om = D(b[2]), *op = D(b[3]);
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < n; i++) {
        double *fi = of + i * (k + m) * 3, *mi = om + i * (k + m) * 3, *pi = op + i * (k + m);
        for (Py_ssize_t a = 0; a < k; a++) {
            for (int c = 0; c < 3; c++) {
                fi[3 * a + c] = at3(&v[0], i, a, c);
                mi[3 * a + c] = at3(&v[1], i, a, c);
            }
            pi[a] = at3(&v[3], i, a, 0);
        }
        const double Li = at3(&v[4], i, 0, 0);
        for (Py_ssize_t j = 0; j < m; j++) {
            for (int c = 0; c < 3; c++) {
                fi[3 * (k + j) + c] = 0.0;
                mi[3 * (k + j) + c] = given ? at3(&v[2], i, j, c) : 0.0;
            }
            pi[k + j] = Li * f[j];
        }
    }
    Py_END_ALLOW_THREADS
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(v, 5);
    release(b, 4);
    return result;
}

/* -- judging the iterates ------------------------------------------------------------ */

/* judge(mapped, x, tips, mframes, frames, frame, norm, last_norm, second, left, growing,
 *       change, ratio, done, grew, tol, least) -> (done, finite, stalled)
 *
 * One step of the second-order iteration judged, for n poses (SecondOrder._iterate says
 * why): mapped, x (n, D) the mapped state and the state mapped; tips (T,) int64 the
 * columns of the links' tips in them; mframes, frames (n, F, 4, 4) their chains' frames,
 * the endpoint's `frame`; norm (n,) |mapped - x|, last_norm (n,) the last one (inf at
 * first); second: whether this is the second step (left from its contraction).
 * Written: change (n,), the largest move of a tip or the endpoint (NaN where one is
 * NaN); ratio (n,) norm / last_norm where last_norm is finite, else 0; left (n,), at the
 * second step, max(least, rho / (1 - rho)), rho = min(ratio where > 0 else 0, 0.999);
 * done (n,) bool, change left < tol; and where every change is finite, grew (n,) bool,
 * norm > last_norm, and growing (n,) int64, the steps it has grown in a row. Returns the
 * poses done, whether every change is finite, and whether a pose not done has grown
 * three steps in a row. */
static PyObject *judge(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 17) {
        PyErr_SetString(PyExc_TypeError, "judge takes 17 arguments");
        return NULL;
    }
    Buf v[2];
    Buf b[12];
    memset(v, 0, sizeof v);
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    Py_ssize_t frame;
    if (index_arg(args[5], &frame, "frame") < 0) return NULL;
    const int second = PyObject_IsTrue(args[8]);
    if (second < 0) return NULL;
    const double tol = PyFloat_AsDouble(args[15]);
    if (tol == -1.0 && PyErr_Occurred()) return NULL;
    const double least = PyFloat_AsDouble(args[16]);
    if (least == -1.0 && PyErr_Occurred()) return NULL;
    const Py_ssize_t any2[2] = {-1, -1};
    if (take_strided(args[0], &v[0], 2, any2, "mapped") < 0) goto done;
    const Py_ssize_t n = v[0].view.shape[0], D = v[0].view.shape[1];
    const Py_ssize_t nd[2] = {n, D};
    if (take_strided(args[1], &v[1], 2, nd, "x") < 0 ||
        take(args[2], &b[0], 1, 0, -1, "tips") < 0 ||
        take(args[3], &b[1], 0, 0, -1, "mframes") < 0)
        goto done;
    const Py_ssize_t T = ITEMS(b[0]);
    const long long *tips = L(b[0]);
    for (Py_ssize_t t = 0; t < T; t++)
        if (tips[t] < 0 || tips[t] >= D) {
            PyErr_SetString(PyExc_ValueError, "tips: a column out of range");
            goto done;
        }
    if (b[1].view.ndim != 4 || b[1].view.shape[0] != n || b[1].view.shape[2] != 4 ||
        b[1].view.shape[3] != 4 || frame >= b[1].view.shape[1]) {
        PyErr_SetString(PyExc_ValueError, "mframes: expected (n, F, 4, 4), frame < F");
        goto done;
    }
    const Py_ssize_t F = b[1].view.shape[1];
    if (take(args[4], &b[2], 0, 0, n * F * 16, "frames") < 0 ||
        take(args[6], &b[3], 0, 0, n, "norm") < 0 ||
        take(args[7], &b[4], 0, 0, n, "last_norm") < 0 ||
        take(args[9], &b[5], 0, 1, n, "left") < 0 ||
        take(args[10], &b[6], 1, 1, n, "growing") < 0 ||
        take(args[11], &b[7], 0, 1, n, "change") < 0 ||
        take(args[12], &b[8], 0, 1, n, "ratio") < 0 ||
        take_flags(args[13], &b[9], 1, n, "done") < 0 ||
        take_flags(args[14], &b[10], 1, n, "grew") < 0)
        goto done;
    const double *mf = D(b[1]), *fr = D(b[2]), *norm = D(b[3]), *last = D(b[4]);
    double *left = D(b[5]), *change = D(b[7]), *ratio = D(b[8]);
    long long *growing = (long long *)b[6].view.buf;
    unsigned char *isdone = (unsigned char *)b[9].view.buf;
    unsigned char *grew = (unsigned char *)b[10].view.buf;
    Py_ssize_t count = 0;
    int finite = 1, stalled = 0;
    for (Py_ssize_t i = 0; i < n; i++) {
        /* The largest move, NaN where any is (as numpy's max). */
        double c = 0.0;
        int nan = 0;
        for (Py_ssize_t t = 0; t < T; t++) {
            const double d = fabs(at3(&v[0], i, tips[t], 0) - at3(&v[1], i, tips[t], 0));
            if (d != d) nan = 1;
            else if (d > c) c = d;
        }
        const double *a = mf + (i * F + frame) * 16, *e = fr + (i * F + frame) * 16;
        for (int r = 0; r < 3; r++) {
            const double d = fabs(a[4 * r + 3] - e[4 * r + 3]);
            if (d != d) nan = 1;
            else if (d > c) c = d;
        }
        change[i] = nan ? NAN : c;
        if (!isfinite(change[i])) finite = 0;
        ratio[i] = isfinite(last[i]) ? norm[i] / last[i] : 0.0;
        if (second) {
            double rho = ratio[i] > 0.0 ? ratio[i] : 0.0;
            rho = rho < 0.999 ? rho : 0.999;
            const double l = rho / (1.0 - rho);
            left[i] = l > least ? l : least;
        }
        isdone[i] = change[i] * left[i] < tol;
        count += isdone[i];
    }
    for (Py_ssize_t i = 0; i < n && finite; i++) {
        grew[i] = norm[i] > last[i];
        growing[i] = grew[i] ? growing[i] + 1 : 0;
        if (growing[i] >= 3 && !isdone[i]) stalled = 1;
    }
    result = Py_BuildValue("(nNN)", count, PyBool_FromLong(finite), PyBool_FromLong(stalled));
done:
    release(v, 2);
    release(b, 12);
    return result;
}

/* -- the buckling probe's step ----------------------------------------------------- */

/* probe_step(disturbed, mapped, rows, tips, first, done, step, near, delta, size, growth,
 *            going) -> going count
 *
 * One step of the probe's disturbances (SecondOrder._disturbed says why): disturbed
 * (m, D) the disturbed states mapped, of the iterates rows (m,) int64 of mapped (n, D);
 * tips (T,) int64 the columns of the links' tips; first (m,) the size of each first
 * mapped disturbance (read from the second step on); done (n,) bool the iterates
 * converged; step: 1 at the first step. Written: delta (m, D) the mapped disturbance,
 * disturbed - mapped[rows], from the second step scaled by first / size; size (m,) its
 * largest tip move (NaN where one is); growth (m,) NaN at the first step, then size /
 * first (inf where not finite); going (m,) bool: not done, and from the second step
 * growing by at least near. */
static PyObject *probe_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 12) {
        PyErr_SetString(PyExc_TypeError, "probe_step takes 12 arguments");
        return NULL;
    }
    Buf v[2];
    Buf b[9];
    memset(v, 0, sizeof v);
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    Py_ssize_t step;
    if (index_arg(args[6], &step, "step") < 0) return NULL;
    const double near = PyFloat_AsDouble(args[7]);
    if (near == -1.0 && PyErr_Occurred()) return NULL;
    const Py_ssize_t any2[2] = {-1, -1};
    if (take_strided(args[0], &v[0], 2, any2, "disturbed") < 0) goto done;
    const Py_ssize_t m = v[0].view.shape[0], D = v[0].view.shape[1];
    const Py_ssize_t anyD[2] = {-1, D};
    if (take_strided(args[1], &v[1], 2, anyD, "mapped") < 0 ||
        take(args[2], &b[0], 1, 0, m, "rows") < 0 ||
        take(args[3], &b[1], 1, 0, -1, "tips") < 0 ||
        take(args[4], &b[2], 0, 0, m, "first") < 0)
        goto done;
    const Py_ssize_t n = v[1].view.shape[0], T = ITEMS(b[1]);
    const long long *rows = L(b[0]), *tips = L(b[1]);
    for (Py_ssize_t r = 0; r < m; r++)
        if (rows[r] < 0 || rows[r] >= n) {
            PyErr_SetString(PyExc_ValueError, "rows: a pose out of range");
            goto done;
        }
    for (Py_ssize_t t = 0; t < T; t++)
        if (tips[t] < 0 || tips[t] >= D) {
            PyErr_SetString(PyExc_ValueError, "tips: a column out of range");
            goto done;
        }
    if (take_flags(args[5], &b[3], 0, n, "done") < 0 ||
        take(args[8], &b[4], 0, 1, m * D, "delta") < 0 ||
        take(args[9], &b[5], 0, 1, m, "size") < 0 ||
        take(args[10], &b[6], 0, 1, m, "growth") < 0 ||
        take_flags(args[11], &b[7], 1, m, "going") < 0)
        goto done;
    const double *first = D(b[2]);
    const unsigned char *isdone = (const unsigned char *)b[3].view.buf;
    double *delta = D(b[4]), *size = D(b[5]), *growth = D(b[6]);
    unsigned char *going = (unsigned char *)b[7].view.buf;
    Py_ssize_t count = 0;
    for (Py_ssize_t r = 0; r < m; r++) {
        double *d = delta + r * D;
        for (Py_ssize_t c = 0; c < D; c++)
            d[c] = at3(&v[0], r, c, 0) - at3(&v[1], rows[r], c, 0);
        double big = 0.0;
        int nan = 0;
        for (Py_ssize_t t = 0; t < T; t++) {
            const double a = fabs(d[tips[t]]);
            if (a != a) nan = 1;
            else if (a > big) big = a;
        }
        size[r] = nan ? NAN : big;
        if (step <= 1) {
            growth[r] = NAN;
            going[r] = !isdone[rows[r]];
        } else {
            const double g = size[r] / first[r], scale = first[r] / size[r];
            growth[r] = isfinite(g) ? g : INFINITY;
            going[r] = !isdone[rows[r]] && growth[r] >= near;
            for (Py_ssize_t c = 0; c < D; c++) d[c] = d[c] * scale;
        }
        count += going[r];
    }
    result = PyLong_FromSsize_t(count);
done:
    release(v, 2);
    release(b, 9);
    return result;
}

/* -- module ------------------------------------------------------------------------- */

static PyMethodDef methods[] = {
    {"bend", (PyCFunction)(void (*)(void))bend, METH_FASTCALL,
     "bend(rot_d, g0, L, q_root, q_tip, forces, loaded, ramps, where, stiff, fit, "
     "base_disp, base_rot, x, wanted, values, weights, disp, rot): a link's beam-column "
     "response plus its first-order one, shortened, into disp and rot."},
    {"shortening", (PyCFunction)(void (*)(void))shortening, METH_FASTCALL,
     "shortening(rot, g0, L, x, fit, wanted, values, weights, out): the sections' "
     "shortening, into out."},
    {"displaced", (PyCFunction)(void (*)(void))displaced, METH_FASTCALL,
     "displaced(disp, g0, L, q_root, q_tip, ramps, ramp_positions, forces, first, points, "
     "nodes, weights, jRb, joint, extra, rows=None): the moment of a link's displaced "
     "loads at its joint, into extra[:, joint, 3:]."},
    {"couples", (PyCFunction)(void (*)(void))couples, METH_FASTCALL,
     "couples(rot, g0, L, length, q_root, q_tip, ramps, ramp_positions, forces, positions, "
     "nodes, weights, moments): the beam-column couples at the nodes, into moments' last 8."},
    {"nodes", (PyCFunction)(void (*)(void))nodes, METH_FASTCALL,
     "nodes(forces, moments, couples, positions, L, fractions, out_forces, out_moments, "
     "out_positions): a link's point loads with the theory's nodes after them, into the "
     "outs."},
    {"judge", (PyCFunction)(void (*)(void))judge, METH_FASTCALL,
     "judge(mapped, x, tips, mframes, frames, frame, norm, last_norm, second, left, "
     "growing, change, ratio, done, grew, tol, least) -> (done, finite, stalled): one "
     "step of the iteration judged, into the outs."},
    {"probe_step", (PyCFunction)(void (*)(void))probe_step, METH_FASTCALL,
     "probe_step(disturbed, mapped, rows, tips, first, done, step, near, delta, size, "
     "growth, going) -> going: one step of the probe's disturbances, into the outs."},
    {"anderson", (PyCFunction)(void (*)(void))anderson, METH_FASTCALL,
     "anderson(mapped, residual, d_mapped, d_residual, history, out): Anderson's next "
     "iterates, into out."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "boomkit._second_order",
    "The second-order iteration's sums (see boomkit/_second_order.c).", -1, methods,
    NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__second_order(void) {
#ifdef HAVE_AVX2_CLONE
    avx2 = __builtin_cpu_supports("avx2") ? 1 : 0;
#endif
    return boomkit_module(&module);
}
