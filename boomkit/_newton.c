/* The exact compensation's Newton steps (boomkit.min_norm, boomkit.compensation), for n
 * poses at once: minimum-norm least squares of 3-row systems, the prioritised step
 * (position first, orientation in the null space it leaves) and the step within the
 * joint ranges.
 *
 * A system a x = b (a: 3 x nv) drops the singular values of a at or below tol. Where the
 * Gram matrix a a^T is well-conditioned (det / trace^2, a lower bound of its smallest
 * eigenvalue, above 2 tol^2 and above 1e-8 trace) the pseudo-inverse is a^T (a a^T)^-1,
 * the adjugate over the determinant; elsewhere a one-sided Jacobi SVD of a^T, which
 * resolves small singular values to their own relative precision.
 */
#include "_kernels.h"

#define MAXNV 64
/* The closed form where the Gram matrix's smallest eigenvalue is provably at least this
 * fraction of its trace (boomkit.min_norm.CONDITION reads it from the module). */
#define CONDITION 1e-8

/* -- one system --------------------------------------------------------------------- */

/* The SVD a = V S U^T of a (3 x nv) by one-sided Jacobi on the columns of a^T: sigma (3),
 * v (3 x 3, columns), u (nv x 3, columns; zero where sigma is). */
static void jacobi_svd(const double *a, int nv, double *sigma, double *v, double *u) {
    /* m = a^T (nv x 3), column c at m[k * 3 + c]. */
    double m[3 * MAXNV];
    for (int k = 0; k < nv; k++)
        for (int c = 0; c < 3; c++) m[3 * k + c] = a[c * nv + k];
    for (int i = 0; i < 9; i++) v[i] = (i % 4 == 0) ? 1.0 : 0.0;
    for (int sweep = 0; sweep < 60; sweep++) {
        int rotated = 0;
        for (int p = 0; p < 2; p++)
            for (int q = p + 1; q < 3; q++) {
                double alpha = 0.0, beta = 0.0, gamma = 0.0;
                for (int k = 0; k < nv; k++) {
                    alpha += m[3 * k + p] * m[3 * k + p];
                    beta += m[3 * k + q] * m[3 * k + q];
                    gamma += m[3 * k + p] * m[3 * k + q];
                }
                if (gamma == 0.0 || !(fabs(gamma) > 1e-16 * sqrt(alpha * beta))) continue;
                rotated = 1;
                const double zeta = (beta - alpha) / (2.0 * gamma);
                const double t = (zeta >= 0.0 ? 1.0 : -1.0) / (fabs(zeta) + sqrt(1.0 + zeta * zeta));
                const double c = 1.0 / sqrt(1.0 + t * t), s = c * t;
                for (int k = 0; k < nv; k++) {
                    const double mp = m[3 * k + p], mq = m[3 * k + q];
                    m[3 * k + p] = c * mp - s * mq;
                    m[3 * k + q] = s * mp + c * mq;
                }
                for (int k = 0; k < 3; k++) {
                    const double vp = v[3 * k + p], vq = v[3 * k + q];
                    v[3 * k + p] = c * vp - s * vq;
                    v[3 * k + q] = s * vp + c * vq;
                }
            }
        if (!rotated) break;
    }
    for (int c = 0; c < 3; c++) {
        double norm = 0.0;
        for (int k = 0; k < nv; k++) norm += m[3 * k + c] * m[3 * k + c];
        norm = sqrt(norm);
        sigma[c] = norm;
        for (int k = 0; k < nv; k++) u[3 * k + c] = norm > 0.0 ? m[3 * k + c] / norm : 0.0;
    }
}

/* x (nv) = a^+ b, singular values <= tol dropped; null (nv x nv) = I - a^+ a when not
 * NULL. Returns 1 where the closed form answered (full row rank, well-conditioned). */
static int min_norm3(const double *a, int nv, const double *b, double tol, double *x,
                     double *null) {
    double g[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            double sum = 0.0;
            for (int k = 0; k < nv; k++) sum += a[i * nv + k] * a[j * nv + k];
            g[3 * i + j] = sum;
        }
    double adj[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            const int p = (i + 1) % 3, q = (i + 2) % 3, r = (j + 1) % 3, s = (j + 2) % 3;
            adj[3 * i + j] = g[3 * p + r] * g[3 * q + s] - g[3 * p + s] * g[3 * q + r];
        }
    const double det = (g[0] * adj[0] + g[1] * adj[1]) + g[2] * adj[2];
    const double trace = (g[0] + g[4]) + g[8];
    const double floor2 = 2.0 * tol * tol, relative = CONDITION * trace;
    const int good = det > trace * trace * (floor2 >= relative ? floor2 : relative);
    double pinv[3 * MAXNV]; /* nv x 3 */
    if (good) {
        double inv[9];
        for (int i = 0; i < 9; i++) inv[i] = adj[i] / det;
        for (int k = 0; k < nv; k++)
            for (int j = 0; j < 3; j++)
                pinv[3 * k + j] = (a[k] * inv[j] + a[nv + k] * inv[3 + j]) + a[2 * nv + k] * inv[6 + j];
    } else {
        double sigma[3], v[9], u[3 * MAXNV];
        jacobi_svd(a, nv, sigma, v, u);
        /* a^+ = U S^+ V^T: pinv[k][j] = sum_c u[k][c] v[j][c] / sigma[c]. */
        double inv_s[3];
        for (int c = 0; c < 3; c++) inv_s[c] = sigma[c] > tol ? 1.0 / sigma[c] : 0.0;
        for (int k = 0; k < nv; k++)
            for (int j = 0; j < 3; j++) {
                double sum = 0.0;
                for (int c = 0; c < 3; c++) sum += u[3 * k + c] * inv_s[c] * v[3 * j + c];
                pinv[3 * k + j] = sum;
            }
    }
    for (int k = 0; k < nv; k++)
        x[k] = (pinv[3 * k] * b[0] + pinv[3 * k + 1] * b[1]) + pinv[3 * k + 2] * b[2];
    if (null)
        for (int k = 0; k < nv; k++)
            for (int l = 0; l < nv; l++)
                null[k * nv + l] =
                    (k == l ? 1.0 : 0.0) -
                    ((pinv[3 * k] * a[l] + pinv[3 * k + 1] * a[nv + l]) + pinv[3 * k + 2] * a[2 * nv + l]);
    return good;
}

/* The scale of the position Jacobian jp (3 x nv) its rcond is relative to: its largest
 * |entry|, at least 1 (NaN kept). */
static double position_scale(const double *jp, int nv) {
    double scale = 0.0;
    for (int i = 0; i < 3 * nv; i++) {
        const double v = fabs(jp[i]);
        if (v > scale || isnan(v)) scale = v;
        if (isnan(scale)) break;
    }
    if (!(scale >= 1.0) && !isnan(scale)) scale = 1.0;
    return scale;
}

/* block (3 x nv) = jo null: the orientation's motions in the position's null space. */
static void in_null(const double *jo, const double *null, int nv, double *block) {
    for (int i = 0; i < 3; i++)
        for (int l = 0; l < nv; l++) {
            double sum = 0.0;
            for (int k = 0; k < nv; k++) sum += jo[i * nv + k] * null[k * nv + l];
            block[i * nv + l] = sum;
        }
}

/* The prioritised step (boomkit.compensation.prioritised_step) of one pose. */
static void prioritised(const double *jp, const double *jo, const double *e_p, const double *e_o,
                        int nv, double rcond, double floor, double max_step, double *step) {
    const double scale = position_scale(jp, nv);
    double dq[MAXNV], null[MAXNV * MAXNV], residual[3], block[3 * MAXNV], z[MAXNV];
    const int full = min_norm3(jp, nv, e_p, rcond * scale, dq, null);
    for (int i = 0; i < 3; i++) {
        double sum = 0.0;
        for (int k = 0; k < nv; k++) sum += jo[i * nv + k] * dq[k];
        residual[i] = e_o[i] - sum;
    }
    in_null(jo, null, nv, block);
    if (nv == 4 && full) {
        /* One motion beyond the position's three: jo null is of rank one, its one singular
         * value |jo null| (Frobenius), its pseudo-inverse (jo null)^T / |jo null|^2. */
        double sigma2 = 0.0;
        for (int i = 0; i < 3 * nv; i++) sigma2 += block[i] * block[i];
        const double coef = sigma2 > floor * floor ? 1.0 / sigma2 : 0.0;
        for (int l = 0; l < nv; l++)
            z[l] = ((residual[0] * block[l] + residual[1] * block[nv + l]) +
                    residual[2] * block[2 * nv + l]) *
                   coef;
    } else {
        double w[MAXNV];
        min_norm3(block, nv, residual, floor, w, NULL);
        for (int k = 0; k < nv; k++) {
            double sum = 0.0;
            for (int l = 0; l < nv; l++) sum += null[k * nv + l] * w[l];
            z[k] = sum;
        }
    }
    double largest = 0.0;
    for (int k = 0; k < nv; k++) {
        step[k] = dq[k] + z[k];
        const double v = fabs(step[k]);
        if (v > largest || isnan(v)) largest = v;
    }
    const double cap = max_step / (largest > 1e-300 ? largest : 1e-300);
    const double factor = cap < 1.0 ? cap : 1.0;
    for (int k = 0; k < nv; k++) step[k] *= factor;
}

/* The projector out (nv x nv) onto the joint motions the prioritised step leaves free
 * (boomkit.compensation.free_directions) of one pose: N L N, N the projector onto the
 * null space of jp (its singular values at or below rcond x position_scale dropped), L
 * that of jo N (those at or below floor dropped), each product summed in k order. */
static void free_motions(const double *jp, const double *jo, int nv, double rcond,
                         double floor, double *out) {
    static const double zero[3] = {0.0, 0.0, 0.0};
    double x[MAXNV], null[MAXNV * MAXNV], left[MAXNV * MAXNV], block[3 * MAXNV];
    double nl[MAXNV * MAXNV];
    min_norm3(jp, nv, zero, rcond * position_scale(jp, nv), x, null);
    in_null(jo, null, nv, block);
    min_norm3(block, nv, zero, floor, x, left);
    for (int i = 0; i < nv; i++)
        for (int j = 0; j < nv; j++) {
            double sum = 0.0;
            for (int k = 0; k < nv; k++) sum += null[i * nv + k] * left[k * nv + j];
            nl[i * nv + j] = sum;
        }
    for (int i = 0; i < nv; i++)
        for (int j = 0; j < nv; j++) {
            double sum = 0.0;
            for (int k = 0; k < nv; k++) sum += nl[i * nv + k] * null[k * nv + j];
            out[i * nv + j] = sum;
        }
}

/* -- the module's functions --------------------------------------------------------- */

/* min_norm(a, b, tol, x, null, full): a (n, 3, nv), b (n, 3), tol (n,); written x (n,
 * nv), null (n, nv, nv) or None, full (n,) bool. */
static PyObject *py_min_norm(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 6) {
        PyErr_SetString(PyExc_TypeError, "min_norm takes 6 arguments");
        return NULL;
    }
    Buf b[6];
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    if (take(args[2], &b[2], 0, 0, -1, "tol") < 0) goto done;
    const Py_ssize_t n = ITEMS(b[2]);
    if (take(args[0], &b[0], 0, 0, -1, "a") < 0) goto done;
    const Py_ssize_t nv = n ? ITEMS(b[0]) / (3 * n) : 0;
    if (n * 3 * nv != ITEMS(b[0]) || nv > MAXNV) {
        PyErr_SetString(PyExc_ValueError, "a: expected (n, 3, nv), nv at most 64");
        goto done;
    }
    const int with_null = args[4] != Py_None;
    if (take(args[1], &b[1], 0, 0, 3 * n, "b") < 0 ||
        take(args[3], &b[3], 0, 1, n * nv, "x") < 0 ||
        (with_null && take(args[4], &b[4], 0, 1, n * nv * nv, "null") < 0) ||
        take_flags(args[5], &b[5], 1, n, "full") < 0)
        goto done;
    {
        const double *a = D(b[0]), *rhs = D(b[1]), *tol = D(b[2]);
        double *x = D(b[3]), *null = with_null ? D(b[4]) : NULL;
        unsigned char *full = (unsigned char *)b[5].view.buf;
        const int m = (int)nv;
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t k = 0; k < n; k++)
            full[k] = (unsigned char)min_norm3(a + 3 * m * k, m, rhs + 3 * k, tol[k], x + m * k,
                                               null ? null + m * m * k : NULL);
        Py_END_ALLOW_THREADS
    }
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(b, 6);
    return result;
}

/* free_directions(jac, rcond, floor, out): jac (n, 6, nv), position rows then
 * orientation rows; written out (n, nv, nv), free_motions of each pose. */
static PyObject *py_free_directions(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 4) {
        PyErr_SetString(PyExc_TypeError, "free_directions takes 4 arguments");
        return NULL;
    }
    const double rcond = PyFloat_AsDouble(args[1]), floor = PyFloat_AsDouble(args[2]);
    if (PyErr_Occurred()) return NULL;
    Buf b[2];
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    if (take(args[0], &b[0], 0, 0, -1, "jac") < 0) goto done;
    const Py_buffer *view = &b[0].view;
    if (view->ndim != 3 || view->shape[1] != 6 || view->shape[2] > MAXNV) {
        PyErr_SetString(PyExc_ValueError, "jac: expected (n, 6, nv), nv at most 64");
        goto done;
    }
    const Py_ssize_t n = view->shape[0];
    const int nv = (int)view->shape[2];
    if (take(args[3], &b[1], 0, 1, n * nv * nv, "out") < 0) goto done;
    {
        const double *jac = D(b[0]);
        double *out = D(b[1]);
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t k = 0; k < n; k++)
            free_motions(jac + 6 * nv * k, jac + 6 * nv * k + 3 * nv, nv, rcond, floor,
                         out + nv * nv * k);
        Py_END_ALLOW_THREADS
    }
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(b, 2);
    return result;
}

/* Parse (rcond, floor, max_step) from three Python floats. */
static int constants(PyObject *const *args, double *out) {
    for (int i = 0; i < 3; i++) {
        out[i] = PyFloat_AsDouble(args[i]);
        if (out[i] == -1.0 && PyErr_Occurred()) return -1;
    }
    return 0;
}

/* prioritised_step(jp, jo, e_p, e_o, rcond, floor, max_step, step): jp, jo (n, 3, nv),
 * e_p, e_o (n, 3); written step (n, nv). */
static PyObject *py_prioritised(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 8) {
        PyErr_SetString(PyExc_TypeError, "prioritised_step takes 8 arguments");
        return NULL;
    }
    Buf b[5];
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    double c[3];
    if (constants(args + 4, c) < 0) return NULL;
    if (take(args[2], &b[2], 0, 0, -1, "e_p") < 0) goto done;
    const Py_ssize_t n = ITEMS(b[2]) / 3;
    if (take(args[0], &b[0], 0, 0, -1, "jp") < 0) goto done;
    const Py_ssize_t nv = n ? ITEMS(b[0]) / (3 * n) : 0;
    if (n * 3 != ITEMS(b[2]) || n * 3 * nv != ITEMS(b[0]) || nv > MAXNV) {
        PyErr_SetString(PyExc_ValueError, "jp: expected (n, 3, nv), nv at most 64");
        goto done;
    }
    if (take(args[1], &b[1], 0, 0, 3 * n * nv, "jo") < 0 ||
        take(args[3], &b[3], 0, 0, 3 * n, "e_o") < 0 ||
        take(args[7], &b[4], 0, 1, n * nv, "step") < 0)
        goto done;
    {
        const double *jp = D(b[0]), *jo = D(b[1]), *ep = D(b[2]), *eo = D(b[3]);
        double *step = D(b[4]);
        const int m = (int)nv;
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t k = 0; k < n; k++)
            prioritised(jp + 3 * m * k, jo + 3 * m * k, ep + 3 * k, eo + 3 * k, m, c[0], c[1], c[2],
                        step + m * k);
        Py_END_ALLOW_THREADS
    }
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(b, 5);
    return result;
}

/* bounded_step(jac, e_p, e_o, q, free, limited, lower, upper, rcond, floor, max_step,
 * out): jac (n, 6, nv) (linear rows, then angular), e_p, e_o (n, 3), q (n, nv), free and
 * limited (n, nv) bool, updated; lower, upper (nv,); written out (n, nv). A joint that
 * the step would take past a limit first is moved to it and stops; the others' step is
 * solved again for what is left (at most one pass per joint). */
static PyObject *py_bounded(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 12) {
        PyErr_SetString(PyExc_TypeError, "bounded_step takes 12 arguments");
        return NULL;
    }
    Buf b[9];
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    double c[3];
    if (constants(args + 8, c) < 0) return NULL;
    if (take(args[6], &b[6], 0, 0, -1, "lower") < 0) goto done;
    const Py_ssize_t nv = ITEMS(b[6]);
    if (nv > MAXNV || nv < 1) {
        PyErr_SetString(PyExc_ValueError, "lower: expected 1 to 64 joints");
        goto done;
    }
    if (take(args[3], &b[3], 0, 0, -1, "q") < 0) goto done;
    const Py_ssize_t n = ITEMS(b[3]) / nv;
    if (n * nv != ITEMS(b[3]) || take(args[0], &b[0], 0, 0, 6 * n * nv, "jac") < 0 ||
        take(args[1], &b[1], 0, 0, 3 * n, "e_p") < 0 ||
        take(args[2], &b[2], 0, 0, 3 * n, "e_o") < 0 ||
        take_flags(args[4], &b[4], 1, n * nv, "free") < 0 ||
        take_flags(args[5], &b[5], 1, n * nv, "limited") < 0 ||
        take(args[7], &b[7], 0, 0, nv, "upper") < 0 ||
        take(args[11], &b[8], 0, 1, n * nv, "out") < 0)
        goto done;
    {
        const double *jac = D(b[0]), *ep = D(b[1]), *eo = D(b[2]), *q = D(b[3]);
        const double *lower = D(b[6]), *upper = D(b[7]);
        unsigned char *free_ = (unsigned char *)b[4].view.buf;
        unsigned char *limited = (unsigned char *)b[5].view.buf;
        double *out = D(b[8]);
        const int m = (int)nv;
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t k = 0; k < n; k++) {
            const double *J = jac + 6 * m * k, *qk = q + m * k;
            unsigned char *fk = free_ + m * k, *lk = limited + m * k;
            double moved[MAXNV], dq[MAXNV], jp[3 * MAXNV], jo[3 * MAXNV];
            for (int j = 0; j < m; j++) moved[j] = 0.0;
            for (int pass = 0; pass < m; pass++) {
                double left_p[3], left_o[3];
                for (int i = 0; i < 3; i++) {
                    double sp = 0.0, so = 0.0;
                    for (int j = 0; j < m; j++) {
                        sp += J[i * m + j] * moved[j];
                        so += J[(3 + i) * m + j] * moved[j];
                    }
                    left_p[i] = ep[3 * k + i] - sp;
                    left_o[i] = eo[3 * k + i] - so;
                    for (int j = 0; j < m; j++) {
                        jp[i * m + j] = J[i * m + j] * (double)fk[j];
                        jo[i * m + j] = J[(3 + i) * m + j] * (double)fk[j];
                    }
                }
                prioritised(jp, jo, left_p, left_o, m, c[0], c[1], c[2], dq);
                int first = -1;
                double nearest = INFINITY, bound_first = 0.0;
                for (int j = 0; j < m; j++) {
                    dq[j] *= (double)fk[j];
                    const double stepped = (qk[j] + moved[j]) + dq[j];
                    const int below = stepped < lower[j];
                    if (!fk[j] || !(below || stepped > upper[j])) continue;
                    const double bound = below ? lower[j] : upper[j];
                    const double reach = ((bound - qk[j]) - moved[j]) / (dq[j] == 0.0 ? 1.0 : dq[j]);
                    if (first < 0 || reach < nearest) {
                        first = j;
                        nearest = reach;
                        bound_first = bound;
                    }
                }
                if (first < 0) break;
                moved[first] = bound_first - qk[first];
                fk[first] = 0;
                lk[first] = 1;
            }
            for (int j = 0; j < m; j++)
                out[m * k + j] = clip((qk[j] + moved[j]) + dq[j], lower[j], upper[j]);
        }
        Py_END_ALLOW_THREADS
    }
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(b, 9);
    return result;
}

/* judge(p_t, r_t, p, r, rows, q, free, previous, best_err, best_q, best_p, best_r,
 *       tol_p, tol_o, e_p, err, e_o, norm_o, done)
 *
 * One Newton iterate of k poses judged (boomkit.compensation.exact_newton): the frames
 * p (k, 3), r (k, 3, 3) against their targets p_t, r_t (k, ...) -> e_p, err, e_o, norm_o
 * as frame_errors; the iterate remembered where it is the nearest yet (best_err, best_q,
 * best_p, best_r at the pose's row of the n poses, q (n, nv) its joints); done (k,) where
 * the position is within tol_p and the orientation within tol_o or no longer moving
 * (|previous - norm_o| < 1e-12), or no joint is free (free (n, nv)); previous (n,) then
 * set to norm_o. rows (k,) int64: each pose's row. */
static PyObject *py_judge(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 19) {
        PyErr_SetString(PyExc_TypeError, "judge takes 19 arguments");
        return NULL;
    }
    Buf b[17];
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    const double tol_p = PyFloat_AsDouble(args[12]), tol_o = PyFloat_AsDouble(args[13]);
    if (PyErr_Occurred()) return NULL;
    if (take(args[4], &b[4], 1, 0, -1, "rows") < 0) goto done;
    const Py_ssize_t k = ITEMS(b[4]);
    if (take(args[7], &b[7], 0, 1, -1, "previous") < 0) goto done;
    const Py_ssize_t n = ITEMS(b[7]);
    if (take(args[5], &b[5], 0, 0, -1, "q") < 0) goto done;
    const Py_ssize_t nv = n ? ITEMS(b[5]) / n : 0;
    if (nv * n != ITEMS(b[5]) || take(args[0], &b[0], 0, 0, 3 * k, "p_t") < 0 ||
        take(args[1], &b[1], 0, 0, 9 * k, "r_t") < 0 || take(args[2], &b[2], 0, 0, 3 * k, "p") < 0 ||
        take(args[3], &b[3], 0, 0, 9 * k, "r") < 0 ||
        take_flags(args[6], &b[6], 1, n * nv, "free") < 0 ||
        take(args[8], &b[8], 0, 1, n, "best_err") < 0 ||
        take(args[9], &b[9], 0, 1, n * nv, "best_q") < 0 ||
        take(args[10], &b[10], 0, 1, 3 * n, "best_p") < 0 ||
        take(args[11], &b[11], 0, 1, 9 * n, "best_r") < 0 ||
        take(args[14], &b[12], 0, 1, 3 * k, "e_p") < 0 ||
        take(args[15], &b[13], 0, 1, k, "err") < 0 ||
        take(args[16], &b[14], 0, 1, 3 * k, "e_o") < 0 ||
        take(args[17], &b[15], 0, 1, k, "norm_o") < 0 ||
        take_flags(args[18], &b[16], 1, k, "done") < 0)
        goto done;
    {
        const long long *rows = L(b[4]);
        for (Py_ssize_t i = 0; i < k; i++)
            if (rows[i] < 0 || rows[i] >= n) {
                PyErr_SetString(PyExc_ValueError, "rows: out of range");
                goto done;
            }
        const double *pt = D(b[0]), *rt = D(b[1]), *p = D(b[2]), *r = D(b[3]), *q = D(b[5]);
        const unsigned char *free_ = (const unsigned char *)b[6].view.buf;
        double *previous = D(b[7]), *best_err = D(b[8]), *best_q = D(b[9]), *best_p = D(b[10]);
        double *best_r = D(b[11]), *ep = D(b[12]), *err = D(b[13]), *eo = D(b[14]);
        double *norm_o = D(b[15]);
        unsigned char *finished = (unsigned char *)b[16].view.buf;
        for (Py_ssize_t i = 0; i < k; i++) {
            const Py_ssize_t row = (Py_ssize_t)rows[i];
            frame_error(pt + 3 * i, rt + 9 * i, p + 3 * i, r + 9 * i, ep + 3 * i, err + i,
                        eo + 3 * i, norm_o + i);
            if (err[i] < best_err[row]) {
                best_err[row] = err[i];
                memcpy(best_q + nv * row, q + nv * row, nv * sizeof(double));
                memcpy(best_p + 3 * row, p + 3 * i, 3 * sizeof(double));
                memcpy(best_r + 9 * row, r + 9 * i, 9 * sizeof(double));
            }
            int any_free = 0;
            for (Py_ssize_t j = 0; j < nv; j++) any_free |= free_[nv * row + j];
            const int still = fabs(previous[row] - norm_o[i]) < 1e-12;
            finished[i] = (unsigned char)(((err[i] < tol_p) && ((norm_o[i] < tol_o) || still)) ||
                                          !any_free);
            previous[row] = norm_o[i];
        }
    }
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(b, 17);
    return result;
}

static PyMethodDef methods[] = {
    {"min_norm", (PyCFunction)(void (*)(void))py_min_norm, METH_FASTCALL,
     "min_norm(a, b, tol, x, null, full): minimum-norm least squares of 3-row systems."},
    {"prioritised_step", (PyCFunction)(void (*)(void))py_prioritised, METH_FASTCALL,
     "prioritised_step(jp, jo, e_p, e_o, rcond, floor, max_step, step): Newton steps."},
    {"bounded_step", (PyCFunction)(void (*)(void))py_bounded, METH_FASTCALL,
     "bounded_step(jac, e_p, e_o, q, free, limited, lower, upper, rcond, floor, max_step, "
     "out): Newton steps within the joint ranges."},
    {"free_directions", (PyCFunction)(void (*)(void))py_free_directions, METH_FASTCALL,
     "free_directions(jac, rcond, floor, out): projectors onto the joint motions the "
     "prioritised step leaves free."},
    {"judge", (PyCFunction)(void (*)(void))py_judge, METH_FASTCALL,
     "judge(p_t, r_t, p, r, rows, q, free, previous, best_err, best_q, best_p, best_r, tol_p, "
     "tol_o, e_p, err, e_o, norm_o, done): a Newton iterate judged and remembered."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "boomkit._newton",
    "The exact compensation's Newton steps (see boomkit/_newton.c).", -1, methods,
    NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__newton(void) {
    PyObject *m = boomkit_module(&module);
    if (m && PyModule_AddObject(m, "CONDITION", PyFloat_FromDouble(CONDITION)) < 0) {
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
