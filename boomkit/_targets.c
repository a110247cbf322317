/* The endpoint-target solver's iterations (boomkit.targets.solve), for n targets at once.
 *
 * task: the task errors e and their Jacobian rows a of a target: the endpoint's position
 *       (e = target - p, a = the frame Jacobian's linear rows) and, with a pitch, the last
 *       link's inclination times the boom's length L (e = L (pitch - asin(d . up)),
 *       a = L (d x up)^T / cos(pitch) J_angular, d = R axis);
 * lm_iteration: one iteration of the least-squares phase: the merit, the damping, the
 *       step accepted or undone, the next rows to evaluate;
 * polish: one step of least W-norm on the task alone;
 * errors: the position and pitch errors, whether the task is met, the joints on a limit;
 * frame: rigid endpoint frames from the joint placements;
 * pick: each row's deflected or rigid chain, of a batch with both;
 * lm_step, task_step: the two steps alone (what the iterations solve).
 *
 * The damped normal equations (symmetric positive definite: eta^2 W on the diagonal) and
 * the task's Gram matrix (regularised) are solved by a Cholesky factorisation written out
 * here, row by row in one order: a target's digits never depend on its batch. A held
 * joint (on a limit, its step pointing outward) keeps its row and column out of both.
 *
 * The solver's constants come from boomkit/targets.py in one float64 array (settings, in
 * the order of the enum below).
 */
#include "_kernels.h"

#define MAXNV 64
#define MAXM 4

enum {
    S_ETA2,          /* weight of the distance to q_from in the least-squares merit */
    S_DAMPING_MIN,   /* least Levenberg-Marquardt damping */
    S_DAMPING_MAX,   /* a row damped this much is stationary */
    S_DAMPING_UP,    /* the damping's factor after a worse step */
    S_DAMPING_DOWN,  /* its divisor after a better one */
    S_MAX_STEP,      /* largest change of a joint in one least-squares step [rad] */
    S_STEP_TOL,      /* stationary below this change [rad] */
    S_AT_LIMIT,      /* a joint this close to a limit is on it [rad] */
    S_POSITION_TOL,  /* the task is met within this distance [m] ... */
    S_PITCH_TOL,     /* ... and this inclination [rad] */
    S_COUNT
};

static int check_nv(Py_ssize_t nv) {
    if (nv < 1 || nv > MAXNV) {
        PyErr_SetString(PyExc_ValueError, "expected 1 to 64 joints");
        return -1;
    }
    return 0;
}

/* An int64 array of rows, each in [0, n). */
static int take_rows(PyObject *obj, Buf *b, Py_ssize_t n, const char *name) {
    if (take(obj, b, 1, 0, -1, name) < 0) return -1;
    const long long *r = L(*b);
    for (Py_ssize_t i = 0; i < ITEMS(*b); i++)
        if (r[i] < 0 || r[i] >= n) {
            PyErr_Format(PyExc_ValueError, "%s: row %lld out of range for %zd targets", name,
                         r[i], n);
            return -1;
        }
    return 0;
}

/* The task's row count m: 3, or 4 with a pitch, from an errors array (n, m). */
static int task_rows(const Buf *e, Py_ssize_t n, Py_ssize_t *m) {
    *m = n ? ITEMS(*e) / n : 3;
    if (n && (*m != 3 && *m != 4)) {
        PyErr_SetString(PyExc_ValueError, "e: expected (n, 3) or (n, 4)");
        return -1;
    }
    if (n && *m * n != ITEMS(*e)) {
        PyErr_SetString(PyExc_ValueError, "e: expected (n, 3) or (n, 4)");
        return -1;
    }
    return 0;
}

/* The largest |x[i]|, NaN if any is NaN (numpy's max). */
static inline double largest_abs(const double *x, int n) {
    double out = 0.0;
    for (int i = 0; i < n; i++) {
        const double v = fabs(x[i]);
        if (isnan(v)) return v;
        if (v > out) out = v;
    }
    return out;
}

/* -- one target ---------------------------------------------------------------------- */

/* Solve h x = g in place (g becomes x) for h (n x n) symmetric positive definite, by
 * Cholesky h = L L^T (L written over h's lower triangle). A pivot that is not positive
 * (h not positive definite in floating point) gives NaN, which the callers refuse. */
static void cholesky_solve(double *h, int n, double *g) {
    for (int j = 0; j < n; j++) {
        double d = h[j * n + j];
        for (int k = 0; k < j; k++) d -= h[j * n + k] * h[j * n + k];
        const double piv = d > 0.0 ? sqrt(d) : NAN;
        h[j * n + j] = piv;
        for (int i = j + 1; i < n; i++) {
            double s = h[i * n + j];
            for (int k = 0; k < j; k++) s -= h[i * n + k] * h[j * n + k];
            h[i * n + j] = s / piv;
        }
    }
    for (int i = 0; i < n; i++) {
        double s = g[i];
        for (int k = 0; k < i; k++) s -= h[i * n + k] * g[k];
        g[i] = s / h[i * n + i];
    }
    for (int i = n - 1; i >= 0; i--) {
        double s = g[i];
        for (int k = i + 1; k < n; k++) s -= h[k * n + i] * g[k];
        g[i] = s / h[i * n + i];
    }
}

/* The Levenberg-Marquardt step dq (nv) on |e|^2 + eta2 |q - q_from|^2_W (a: m x nv):
 * (A^T A + eta2 W + damping diag(A^T A + eta2 W)) dq = A^T e - eta2 W offset, a held joint
 * (held[i]; held NULL: none) out of the system and its step 0. */
static void lm_solve(const double *a, const double *e, int m, int nv, const double *offset,
                     const double *w, const unsigned char *held, double damping, double eta2,
                     double *dq) {
    double h[MAXNV * MAXNV];
    for (int i = 0; i < nv; i++) {
        const int hi = held && held[i];
        for (int j = 0; j < nv; j++) {
            if (hi || (held && held[j])) {
                h[i * nv + j] = i == j ? 1.0 : 0.0;
                continue;
            }
            double s = 0.0;
            for (int k = 0; k < m; k++) s += a[k * nv + i] * a[k * nv + j];
            if (i == j) {
                s += eta2 * w[i];
                s += damping * s;
            }
            h[i * nv + j] = s;
        }
        if (hi) {
            dq[i] = 0.0;
            continue;
        }
        double s = 0.0;
        for (int k = 0; k < m; k++) s += a[k * nv + i] * e[k];
        dq[i] = s - (eta2 * w[i]) * offset[i];
    }
    cholesky_solve(h, nv, dq);
}

/* The step dq (nv) of least W-norm that meets a dq = e (a: m x nv), held joints out:
 * dq = W^-1 A^T lam, (A W^-1 A^T + 1e-12 tr/m I) lam = e. */
static void task_solve(const double *a, const double *e, int m, int nv, const double *w,
                       const unsigned char *held, double *dq) {
    double aw[MAXM * MAXNV], gram[MAXM * MAXM], lam[MAXM];
    for (int k = 0; k < m; k++)
        for (int i = 0; i < nv; i++)
            aw[k * nv + i] = (held && held[i]) ? 0.0 : a[k * nv + i] * (1.0 / w[i]);
    double trace = 0.0;
    for (int k = 0; k < m; k++)
        for (int l = 0; l < m; l++) {
            double s = 0.0;
            for (int i = 0; i < nv; i++)
                if (!(held && held[i])) s += aw[k * nv + i] * a[l * nv + i];
            gram[k * m + l] = s;
            if (k == l) trace += s;
        }
    /* A little regularisation (relative; 1e-300 where every joint is held) keeps the
     * system solvable where the task is singular. */
    const double reg = 1e-12 * (trace / m + 1e-300);
    for (int k = 0; k < m; k++) {
        gram[k * m + k] += reg;
        lam[k] = e[k];
    }
    cholesky_solve(gram, m, lam);
    for (int i = 0; i < nv; i++) {
        double s = 0.0;
        for (int k = 0; k < m; k++) s += aw[k * nv + i] * lam[k];
        dq[i] = s;
    }
}

/* Joints on a limit whose step points outward; returns whether any is. */
static int held_joints(const double *q, const double *dq, const double *lower,
                       const double *upper, int nv, double slack, unsigned char *held) {
    int any = 0;
    for (int i = 0; i < nv; i++) {
        held[i] = (unsigned char)((q[i] <= lower[i] + slack && dq[i] < 0.0) ||
                                  (q[i] >= upper[i] - slack && dq[i] > 0.0));
        any |= held[i];
    }
    return any;
}

/* The task of one target: e (m) and a (m x nv) from its endpoint frame (4 x 4) and frame
 * Jacobian (6 x nv); pitch NULL: no pitch task (m = 3). Returns the last link's
 * inclination, NaN without an axis. */
static double task_row(const double *frame, const double *jac, int nv, const double *target,
                       const double *pitch, double length, const double *axis,
                       const double *up, double *e, double *a) {
    for (int i = 0; i < 3; i++) {
        e[i] = target[i] - frame[4 * i + 3];
        for (int j = 0; j < nv; j++) a[i * nv + j] = jac[i * nv + j];
    }
    if (!axis) return NAN;
    double d[3];
    for (int i = 0; i < 3; i++)
        d[i] = (frame[4 * i] * axis[0] + frame[4 * i + 1] * axis[1]) + frame[4 * i + 2] * axis[2];
    const double sin_ = clip((d[0] * up[0] + d[1] * up[1]) + d[2] * up[2], -1.0, 1.0);
    const double now = asin(sin_);
    if (pitch) {
        /* d(sin pitch)/dt = up . (omega x d) = omega . (d x up). */
        double cos_ = sqrt(1.0 - sin_ * sin_);
        cos_ = cos_ < 1e-9 ? 1e-9 : cos_;
        const double x[3] = {(d[1] * up[2] - d[2] * up[1]) / cos_,
                             (d[2] * up[0] - d[0] * up[2]) / cos_,
                             (d[0] * up[1] - d[1] * up[0]) / cos_};
        e[3] = length * (*pitch - now);
        for (int j = 0; j < nv; j++)
            a[3 * nv + j] =
                length * ((x[0] * jac[3 * nv + j] + x[1] * jac[4 * nv + j]) + x[2] * jac[5 * nv + j]);
    }
    return now;
}

/* Whether the task errors e (m) are within the tolerances; its position error [m] and
 * pitch error [rad] (0 without a pitch task). */
static int met_row(const double *e, int m, double length, const double *s, double *position,
                   double *pitch) {
    *position = sqrt((e[0] * e[0] + e[1] * e[1]) + e[2] * e[2]);
    *pitch = m == 4 ? fabs(e[3]) / length : 0.0;
    return *position < s[S_POSITION_TOL] && (m < 4 || *pitch < s[S_PITCH_TOL]);
}

/* -- argument plumbing ----------------------------------------------------------------- */

typedef struct {
    Buf bufs[8]; /* frames, jac, position, pitch, axis, up, and two spare */
    const double *frames, *jac, *position, *pitch, *axis, *up;
    Py_ssize_t k, nf, end, n, nv, m;
    double length;
} Chain;

/* Parse (frames, end, jac, rows, position, pitch, length, axis, up) for k rows of n
 * targets: frames (k, f, 4, 4), end the endpoint frame's index among them, jac (k, 6, nv),
 * rows (k,) int64 (parsed by the caller into rows_buf), position (n, 3), pitch (n,) or
 * None, length [m], axis (3,) or None, up (3,). */
static int take_chain(PyObject *const *args, Chain *c, Buf *rows_buf, Py_ssize_t n,
                      Py_ssize_t nv) {
    memset(c->bufs, 0, sizeof c->bufs);
    c->n = n;
    c->nv = nv;
    if (take(args[3], rows_buf, 1, 0, -1, "rows") < 0) return -1;
    c->k = ITEMS(*rows_buf);
    const long long *r = L(*rows_buf);
    for (Py_ssize_t i = 0; i < c->k; i++)
        if (r[i] < 0 || r[i] >= n) {
            PyErr_Format(PyExc_ValueError, "rows: row %lld out of range for %zd targets", r[i],
                         n);
            return -1;
        }
    c->end = PyLong_AsSsize_t(args[1]);
    if (c->end == -1 && PyErr_Occurred()) return -1;
    if (take(args[0], &c->bufs[0], 0, 0, -1, "frames") < 0) return -1;
    c->nf = c->k ? ITEMS(c->bufs[0]) / (16 * c->k) : 1;
    if ((c->k && c->nf * 16 * c->k != ITEMS(c->bufs[0])) || c->end < 0 ||
        (c->k && c->end >= c->nf)) {
        PyErr_SetString(PyExc_ValueError, "frames: expected (k, f, 4, 4) and end < f");
        return -1;
    }
    if (take(args[2], &c->bufs[1], 0, 0, 6 * nv * c->k, "jac") < 0 ||
        take(args[4], &c->bufs[2], 0, 0, 3 * n, "position") < 0)
        return -1;
    const int with_pitch = args[5] != Py_None, with_axis = args[7] != Py_None;
    if (with_pitch && !with_axis) {
        PyErr_SetString(PyExc_ValueError, "a pitch task needs the pitch axis");
        return -1;
    }
    if ((with_pitch && take(args[5], &c->bufs[3], 0, 0, n, "pitch") < 0) ||
        (with_axis && take(args[7], &c->bufs[4], 0, 0, 3, "axis") < 0) ||
        take(args[8], &c->bufs[5], 0, 0, 3, "up") < 0)
        return -1;
    c->length = PyFloat_AsDouble(args[6]);
    if (c->length == -1.0 && PyErr_Occurred()) return -1;
    if (!(c->length > 0.0)) {
        PyErr_SetString(PyExc_ValueError, "length: expected a length > 0 [m]");
        return -1;
    }
    c->frames = D(c->bufs[0]);
    c->jac = D(c->bufs[1]);
    c->position = D(c->bufs[2]);
    c->pitch = with_pitch ? D(c->bufs[3]) : NULL;
    c->axis = with_axis ? D(c->bufs[4]) : NULL;
    c->up = D(c->bufs[5]);
    c->m = with_pitch ? 4 : 3;
    return 0;
}

/* The task of compacted row i (target g). */
static inline double chain_task(const Chain *c, Py_ssize_t i, long long g, double *e, double *a) {
    const int nv = (int)c->nv;
    return task_row(c->frames + 16 * (i * c->nf + c->end), c->jac + 6 * nv * i, nv,
                    c->position + 3 * g, c->pitch ? c->pitch + g : NULL, c->length, c->axis,
                    c->up, e, a);
}

/* Compacted row i's endpoint, endpoint frame and frame Jacobian, kept at its target's row g
 * of endpoint (n, 3), frame (n, 4, 4) and jac (n, 6, nv): the chain at each target's last
 * evaluated pose, which a solve starting there reads instead of evaluating it again. */
static inline void keep_row(const Chain *c, Py_ssize_t i, long long g, double *endpoint,
                            double *frame, double *jac) {
    const double *fr = c->frames + 16 * (i * c->nf + c->end);
    const Py_ssize_t size = 6 * c->nv;
    for (int r = 0; r < 3; r++) endpoint[3 * g + r] = fr[4 * r + 3];
    memcpy(frame + 16 * g, fr, 16 * sizeof(double));
    memcpy(jac + size * g, c->jac + size * i, (size_t)size * sizeof(double));
}

static int take_settings(PyObject *obj, Buf *b) {
    return take(obj, b, 0, 0, S_COUNT, "settings");
}

/* -- the module's functions ------------------------------------------------------------ */

/* frame(oMi, joint, placement, out): oMi (n, nj, 4, 4) joint placements, joint the frame's
 * parent, placement (4, 4) the frame in it; written out (n, 1, 4, 4) = oMi[joint]
 * placement (compose44, as the chain kernel composes the rigid frames). */
static PyObject *py_frame(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 4) {
        PyErr_SetString(PyExc_TypeError, "frame takes 4 arguments");
        return NULL;
    }
    Buf b[3];
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    const Py_ssize_t joint = PyLong_AsSsize_t(args[1]);
    if (joint == -1 && PyErr_Occurred()) return NULL;
    if (take(args[3], &b[2], 0, 1, -1, "out") < 0 || take(args[0], &b[0], 0, 0, -1, "oMi") < 0 ||
        take(args[2], &b[1], 0, 0, 16, "placement") < 0)
        goto done;
    const Py_ssize_t n = ITEMS(b[2]) / 16;
    const Py_ssize_t nj = n ? ITEMS(b[0]) / (16 * n) : 0;
    if (n * 16 != ITEMS(b[2]) || (n && nj * 16 * n != ITEMS(b[0])) || joint < 0 ||
        (n && joint >= nj)) {
        PyErr_SetString(PyExc_ValueError, "expected oMi (n, nj, 4, 4), out (n, 1, 4, 4), joint < nj");
        goto done;
    }
    {
        const double *oMi = D(b[0]), *fp = D(b[1]);
        double *out = D(b[2]);
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t k = 0; k < n; k++) compose44(oMi + 16 * (k * nj + joint), fp, out + 16 * k);
        Py_END_ALLOW_THREADS
    }
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(b, 3);
    return result;
}

/* pick(bent, frames_d, frames_r, end, oD, oMi, frames, placements): of k rows' deflected
 * and rigid chains (frames_d, frames_r (k, f, 4, 4), oD, oMi (k, nj, 4, 4)), row i's
 * deflected ones where bent[i] (k,) bool, else its rigid ones, copied: written frames
 * (k, 1, 4, 4) (the endpoint's, index end among the f) and placements (k, nj, 4, 4). */
static PyObject *py_pick(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 8) {
        PyErr_SetString(PyExc_TypeError, "pick takes 8 arguments");
        return NULL;
    }
    Buf b[7]; /* bent, frames_d, frames_r, oD, oMi, frames, placements */
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    const Py_ssize_t end = PyLong_AsSsize_t(args[3]);
    if (end == -1 && PyErr_Occurred()) return NULL;
    if (take(args[6], &b[5], 0, 1, -1, "frames") < 0) goto done;
    const Py_ssize_t k = ITEMS(b[5]) / 16;
    if (take_flags(args[0], &b[0], 0, k, "bent") < 0 ||
        take(args[1], &b[1], 0, 0, -1, "frames_d") < 0 ||
        take(args[2], &b[2], 0, 0, ITEMS(b[1]), "frames_r") < 0 ||
        take(args[7], &b[6], 0, 1, -1, "placements") < 0 ||
        take(args[4], &b[3], 0, 0, ITEMS(b[6]), "oD") < 0 ||
        take(args[5], &b[4], 0, 0, ITEMS(b[6]), "oMi") < 0)
        goto done;
    const Py_ssize_t nf = k ? ITEMS(b[1]) / (16 * k) : 1, nj = k ? ITEMS(b[6]) / (16 * k) : 1;
    if (k * 16 != ITEMS(b[5]) || (k && (nf * 16 * k != ITEMS(b[1]) || nj * 16 * k != ITEMS(b[6]))) ||
        end < 0 || end >= nf) {
        PyErr_SetString(PyExc_ValueError,
                        "expected frames_d, frames_r (k, f, 4, 4), oD, oMi and placements "
                        "(k, nj, 4, 4), frames (k, 1, 4, 4) and end < f");
        goto done;
    }
    {
        const unsigned char *bent = (const unsigned char *)b[0].view.buf;
        const double *fd = D(b[1]), *fr = D(b[2]), *od = D(b[3]), *om = D(b[4]);
        double *frames = D(b[5]), *placements = D(b[6]);
        const size_t chain = (size_t)(16 * nj);
        for (Py_ssize_t i = 0; i < k; i++) {
            memcpy(frames + 16 * i, (bent[i] ? fd : fr) + 16 * (i * nf + end), 16 * sizeof(double));
            memcpy(placements + chain * i, (bent[i] ? od : om) + chain * i, chain * sizeof(double));
        }
    }
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(b, 7);
    return result;
}

/* task(frames, end, jac, rows, position, pitch, length, axis, up, e, a, endpoint, now,
 * frame, jac_out): the task of k rows (see take_chain), written at their targets' rows of
 * e (n, m), a (n, m, nv), endpoint (n, 3) and now (n,) (the last link's inclination
 * [rad]), and their chain at frame (n, 4, 4) and jac_out (n, 6, nv) (see keep_row). */
static PyObject *py_task(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 15) {
        PyErr_SetString(PyExc_TypeError, "task takes 15 arguments");
        return NULL;
    }
    Chain c;
    Buf b[7]; /* rows, e, a, endpoint, now, frame, jac_out */
    memset(b, 0, sizeof b);
    memset(c.bufs, 0, sizeof c.bufs);
    PyObject *result = NULL;
    if (take(args[12], &b[4], 0, 1, -1, "now") < 0) goto done;
    const Py_ssize_t n = ITEMS(b[4]);
    if (take(args[9], &b[1], 0, 1, -1, "e") < 0) goto done;
    Py_ssize_t m;
    if (task_rows(&b[1], n, &m) < 0) goto done;
    if (take(args[10], &b[2], 0, 1, -1, "a") < 0) goto done;
    const Py_ssize_t nv = n ? ITEMS(b[2]) / (m * n) : 1;
    if ((n && nv * m * n != ITEMS(b[2])) || check_nv(nv) < 0) {
        if (!PyErr_Occurred()) PyErr_SetString(PyExc_ValueError, "a: expected (n, m, nv)");
        goto done;
    }
    if (take(args[11], &b[3], 0, 1, 3 * n, "endpoint") < 0 ||
        take(args[13], &b[5], 0, 1, 16 * n, "frame") < 0 ||
        take(args[14], &b[6], 0, 1, 6 * nv * n, "jac_out") < 0 ||
        take_chain(args, &c, &b[0], n, nv) < 0)
        goto done;
    if (n && c.m != m) {
        PyErr_SetString(PyExc_ValueError, "e: 4 columns with a pitch task, 3 without");
        goto done;
    }
    {
        const long long *rows = L(b[0]);
        double *e = D(b[1]), *a = D(b[2]), *endpoint = D(b[3]), *now = D(b[4]);
        double *frame = D(b[5]), *jac_out = D(b[6]);
        const int mi = (int)m, nvi = (int)nv;
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t i = 0; i < c.k; i++) {
            const long long g = rows[i];
            now[g] = chain_task(&c, i, g, e + mi * g, a + mi * nvi * g);
            keep_row(&c, i, g, endpoint, frame, jac_out);
        }
        Py_END_ALLOW_THREADS
    }
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(c.bufs, 8);
    release(b, 7);
    return result;
}

/* lm_iteration(frames, end, jac, rows, position, pitch, length, axis, up, q, q_prev,
 * q_ref, w, damping, merit, iterations, lower, upper, settings, next, e, a, endpoint, now,
 * final, frame, jac_out) -> count
 *
 * One least-squares iteration of the k rows just evaluated (see take_chain) of n targets:
 * q, q_prev, q_ref (n, nv); w, lower, upper (nv,); damping, merit (n,) and iterations (n,)
 * int64, updated. A row whose merit |e/L|^2 + eta2 |q - q_ref|^2_W is worse than its last
 * goes back to its last pose, damped more; a better one is damped less and steps (the
 * Levenberg-Marquardt step, held joints out, at most MAX_STEP, within the ranges). Written
 * next (k,) int64: the rows to evaluate next, those that stepped or were undone, in the
 * order of rows (all of them, in order, when count is k); returns their count. A row stops
 * when its step moves no joint more than STEP_TOL or its damping reaches DAMPING_MAX.
 *
 * Each row's task at the pose just evaluated is written at its target's row of e (n, m),
 * a (n, m, nv), endpoint (n, 3), now (n,), frame (n, 4, 4) and jac_out (n, 6, nv) (as task
 * writes them), and final (n,) bool
 * says whether that pose is the row's last: it stopped there, so the task-only phase
 * starts from what was evaluated rather than evaluating it again. */
static PyObject *py_lm_iteration(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 27) {
        PyErr_SetString(PyExc_TypeError, "lm_iteration takes 27 arguments");
        return NULL;
    }
    Chain c;
    Buf b[19]; /* rows, q, q_prev, q_ref, w, damping, merit, iterations, lower, upper,
                  settings, next, e, a, endpoint, now, final, frame, jac_out */
    memset(b, 0, sizeof b);
    memset(c.bufs, 0, sizeof c.bufs);
    PyObject *result = NULL;
    if (take(args[12], &b[4], 0, 0, -1, "w") < 0) goto done;
    const Py_ssize_t nv = ITEMS(b[4]);
    if (check_nv(nv) < 0 || take(args[13], &b[5], 0, 1, -1, "damping") < 0) goto done;
    const Py_ssize_t n = ITEMS(b[5]);
    if (take(args[9], &b[1], 0, 1, n * nv, "q") < 0 ||
        take(args[10], &b[2], 0, 1, n * nv, "q_prev") < 0 ||
        take(args[11], &b[3], 0, 0, n * nv, "q_ref") < 0 ||
        take(args[14], &b[6], 0, 1, n, "merit") < 0 ||
        take(args[15], &b[7], 1, 1, n, "iterations") < 0 ||
        take(args[16], &b[8], 0, 0, nv, "lower") < 0 ||
        take(args[17], &b[9], 0, 0, nv, "upper") < 0 || take_settings(args[18], &b[10]) < 0 ||
        take_chain(args, &c, &b[0], n, nv) < 0 || take(args[19], &b[11], 1, 1, c.k, "next") < 0 ||
        take(args[20], &b[12], 0, 1, n * c.m, "e") < 0 ||
        take(args[21], &b[13], 0, 1, n * c.m * nv, "a") < 0 ||
        take(args[22], &b[14], 0, 1, 3 * n, "endpoint") < 0 ||
        take(args[23], &b[15], 0, 1, n, "now") < 0 || take_flags(args[24], &b[16], 1, n, "final") < 0 ||
        take(args[25], &b[17], 0, 1, 16 * n, "frame") < 0 ||
        take(args[26], &b[18], 0, 1, 6 * nv * n, "jac_out") < 0)
        goto done;
    Py_ssize_t count = 0;
    {
        const long long *rows = L(b[0]);
        double *q = D(b[1]), *q_prev = D(b[2]), *damping = D(b[5]), *merit = D(b[6]);
        const double *q_ref = D(b[3]), *w = D(b[4]), *lower = D(b[8]), *upper = D(b[9]);
        const double *s = D(b[10]);
        long long *iterations = (long long *)b[7].view.buf, *next = (long long *)b[11].view.buf;
        double *e_out = D(b[12]), *a_out = D(b[13]), *endpoint = D(b[14]), *now_out = D(b[15]);
        double *frame = D(b[17]), *jac_out = D(b[18]);
        unsigned char *final = (unsigned char *)b[16].view.buf;
        const int m = (int)c.m, nvi = (int)nv;
        const double length = c.length;
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t i = 0; i < c.k; i++) {
            const long long g = rows[i];
            double e[MAXM], a[MAXM * MAXNV], offset[MAXNV], dq[MAXNV], stepped[MAXNV];
            unsigned char held[MAXNV];
            double *qg = q + nvi * g;
            const double *rg = q_ref + nvi * g;
            now_out[g] = chain_task(&c, i, g, e, a);
            memcpy(e_out + m * g, e, m * sizeof(double));
            memcpy(a_out + m * nvi * g, a, m * nvi * sizeof(double));
            keep_row(&c, i, g, endpoint, frame, jac_out);
            final[g] = 0;
            double ee = 0.0, oo = 0.0;
            for (int r = 0; r < m; r++) {
                e[r] /= length;
                for (int j = 0; j < nvi; j++) a[r * nvi + j] /= length;
                ee += e[r] * e[r];
            }
            for (int j = 0; j < nvi; j++) {
                const double o = (qg[j] - rg[j]) * sqrt(w[j]);
                oo += o * o;
            }
            const double now = ee + s[S_ETA2] * oo;
            iterations[g] += 1;
            if (now > merit[g]) {
                /* Undone and retried more damped (its start evaluated again), unless
                 * damped so much that it is stationary. */
                memcpy(qg, q_prev + nvi * g, nvi * sizeof(double));
                damping[g] *= s[S_DAMPING_UP];
                if (damping[g] < s[S_DAMPING_MAX]) next[count++] = g;
                continue;
            }
            const double d = damping[g] / s[S_DAMPING_DOWN];
            damping[g] = d < s[S_DAMPING_MIN] ? s[S_DAMPING_MIN] : d;
            merit[g] = now;
            for (int j = 0; j < nvi; j++) offset[j] = qg[j] - rg[j];
            lm_solve(a, e, m, nvi, offset, w, NULL, damping[g], s[S_ETA2], dq);
            if (held_joints(qg, dq, lower, upper, nvi, s[S_AT_LIMIT], held))
                lm_solve(a, e, m, nvi, offset, w, held, damping[g], s[S_ETA2], dq);
            const double big = largest_abs(dq, nvi);
            const double cap = s[S_MAX_STEP] / (big > 1e-300 || isnan(big) ? big : 1e-300);
            const double factor = cap < 1.0 || isnan(cap) ? cap : 1.0;
            for (int j = 0; j < nvi; j++) {
                stepped[j] = clip(qg[j] + dq[j] * factor, lower[j], upper[j]);
                offset[j] = stepped[j] - qg[j];
            }
            const double moved = largest_abs(offset, nvi);
            /* Stationary: nothing left to gain, or no step small enough to gain it. */
            const int go = moved > s[S_STEP_TOL] && damping[g] < s[S_DAMPING_MAX];
            memcpy(q_prev + nvi * g, qg, nvi * sizeof(double));
            if (go) {
                memcpy(qg, stepped, nvi * sizeof(double));
                next[count++] = g;
            } else {
                final[g] = 1;
            }
        }
        Py_END_ALLOW_THREADS
    }
    result = PyLong_FromSsize_t(count);
done:
    release(c.bufs, 8);
    release(b, 19);
    return result;
}

/* polish(e, a, rows, q, w, lower, upper, iterations, length, settings, near, next) -> count
 *
 * One step of the task-only phase for the rows (k,) int64 of n targets whose task e (n, m)
 * is not met and within near of it (|e| < near, the task's whole error [m]; inf: every
 * row): the step of least W-norm meeting a (n, m, nv) dq = e, held joints out, clipped to
 * the ranges; q (n, nv) and iterations (n,) int64 updated. Written next (k,) int64: the
 * rows stepped, in order; returns their count. A row whose step is not finite (a task no
 * free joint can move) stops where it is. */
static PyObject *py_polish(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 12) {
        PyErr_SetString(PyExc_TypeError, "polish takes 12 arguments");
        return NULL;
    }
    Buf b[10]; /* e, a, rows, q, w, lower, upper, iterations, settings, next */
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    const double length = PyFloat_AsDouble(args[8]);
    if (length == -1.0 && PyErr_Occurred()) return NULL;
    const double near = PyFloat_AsDouble(args[10]);
    if (near == -1.0 && PyErr_Occurred()) return NULL;
    if (take(args[4], &b[4], 0, 0, -1, "w") < 0) goto done;
    const Py_ssize_t nv = ITEMS(b[4]);
    if (check_nv(nv) < 0 || take(args[7], &b[7], 1, 1, -1, "iterations") < 0) goto done;
    const Py_ssize_t n = ITEMS(b[7]);
    Py_ssize_t m;
    if (take(args[0], &b[0], 0, 0, -1, "e") < 0 || task_rows(&b[0], n, &m) < 0 ||
        take(args[1], &b[1], 0, 0, n * m * nv, "a") < 0 || take_rows(args[2], &b[2], n, "rows") < 0 ||
        take(args[3], &b[3], 0, 1, n * nv, "q") < 0 ||
        take(args[5], &b[5], 0, 0, nv, "lower") < 0 ||
        take(args[6], &b[6], 0, 0, nv, "upper") < 0 || take_settings(args[9], &b[8]) < 0 ||
        take(args[11], &b[9], 1, 1, ITEMS(b[2]), "next") < 0)
        goto done;
    if (!(length > 0.0)) {
        PyErr_SetString(PyExc_ValueError, "length: expected a length > 0 [m]");
        goto done;
    }
    Py_ssize_t count = 0;
    {
        const double *e = D(b[0]), *a = D(b[1]), *w = D(b[4]), *lower = D(b[5]), *upper = D(b[6]);
        const double *s = D(b[8]);
        const long long *rows = L(b[2]);
        double *q = D(b[3]);
        long long *iterations = (long long *)b[7].view.buf, *next = (long long *)b[9].view.buf;
        const Py_ssize_t k = ITEMS(b[2]);
        const int mi = (int)m, nvi = (int)nv;
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t i = 0; i < k; i++) {
            const long long g = rows[i];
            const double *eg = e + mi * g, *ag = a + mi * nvi * g;
            double *qg = q + nvi * g, dq[MAXNV], position, pitch;
            unsigned char held[MAXNV];
            if (met_row(eg, mi, length, s, &position, &pitch)) continue;
            double ee = 0.0;
            for (int r = 0; r < mi; r++) ee += eg[r] * eg[r];
            if (!(sqrt(ee) < near)) continue;
            task_solve(ag, eg, mi, nvi, w, NULL, dq);
            if (held_joints(qg, dq, lower, upper, nvi, s[S_AT_LIMIT], held))
                task_solve(ag, eg, mi, nvi, w, held, dq);
            int finite = 1;
            for (int j = 0; j < nvi; j++) finite &= isfinite(dq[j]) != 0;
            if (!finite) continue;
            for (int j = 0; j < nvi; j++) qg[j] = clip(qg[j] + dq[j], lower[j], upper[j]);
            iterations[g] += 1;
            next[count++] = g;
        }
        Py_END_ALLOW_THREADS
    }
    result = PyLong_FromSsize_t(count);
done:
    release(b, 10);
    return result;
}

/* errors(e, q, lower, upper, length, settings, position, pitch, met, at_limit): e (n, m),
 * q (n, nv), lower, upper (nv,); written position (n,) |e[:3]| [m], pitch (n,) |e[3]| /
 * length [rad] (0 without a pitch task), met (n,) bool: both within the tolerances, and
 * at_limit (n, nv) bool: the joints within AT_LIMIT of a limit. */
static PyObject *py_errors(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 10) {
        PyErr_SetString(PyExc_TypeError, "errors takes 10 arguments");
        return NULL;
    }
    Buf b[9]; /* e, settings, position, pitch, met, q, lower, upper, at_limit */
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    const double length = PyFloat_AsDouble(args[4]);
    if (length == -1.0 && PyErr_Occurred()) return NULL;
    if (take(args[6], &b[2], 0, 1, -1, "position") < 0) goto done;
    const Py_ssize_t n = ITEMS(b[2]);
    Py_ssize_t m;
    if (take(args[2], &b[6], 0, 0, -1, "lower") < 0) goto done;
    const Py_ssize_t nv = ITEMS(b[6]);
    if (check_nv(nv) < 0 || take(args[0], &b[0], 0, 0, -1, "e") < 0 ||
        task_rows(&b[0], n, &m) < 0 || take(args[1], &b[5], 0, 0, n * nv, "q") < 0 ||
        take(args[3], &b[7], 0, 0, nv, "upper") < 0 || take_settings(args[5], &b[1]) < 0 ||
        take(args[7], &b[3], 0, 1, n, "pitch") < 0 || take_flags(args[8], &b[4], 1, n, "met") < 0 ||
        take_flags(args[9], &b[8], 1, n * nv, "at_limit") < 0)
        goto done;
    if (!(length > 0.0)) {
        PyErr_SetString(PyExc_ValueError, "length: expected a length > 0 [m]");
        goto done;
    }
    {
        const double *e = D(b[0]), *s = D(b[1]);
        double *position = D(b[2]), *pitch = D(b[3]);
        const double *q = D(b[5]), *lower = D(b[6]), *upper = D(b[7]);
        unsigned char *met = (unsigned char *)b[4].view.buf, *at_limit = (unsigned char *)b[8].view.buf;
        const int mi = (int)m, nvi = (int)nv;
        for (Py_ssize_t g = 0; g < n; g++) {
            met[g] = (unsigned char)met_row(e + mi * g, mi, length, s, position + g, pitch + g);
            for (int j = 0; j < nvi; j++) {
                const double v = q[nvi * g + j];
                at_limit[nvi * g + j] = (unsigned char)(v <= lower[j] + s[S_AT_LIMIT] ||
                                                        v >= upper[j] - s[S_AT_LIMIT]);
            }
        }
    }
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(b, 9);
    return result;
}

/* lm_step(a, e, offset, w, held, damping, eta2, out): a (n, m, nv), e (n, m), offset (n, nv)
 * = q - q_from, w (nv,), held (n, nv) bool, damping (n,); written out (n, nv): the
 * Levenberg-Marquardt step of lm_iteration. */
static PyObject *py_lm_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 8) {
        PyErr_SetString(PyExc_TypeError, "lm_step takes 8 arguments");
        return NULL;
    }
    Buf b[7]; /* a, e, offset, w, held, damping, out */
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    const double eta2 = PyFloat_AsDouble(args[6]);
    if (eta2 == -1.0 && PyErr_Occurred()) return NULL;
    if (take(args[3], &b[3], 0, 0, -1, "w") < 0) goto done;
    const Py_ssize_t nv = ITEMS(b[3]);
    if (check_nv(nv) < 0 || take(args[5], &b[5], 0, 0, -1, "damping") < 0) goto done;
    const Py_ssize_t n = ITEMS(b[5]);
    Py_ssize_t m;
    if (take(args[1], &b[1], 0, 0, -1, "e") < 0 || task_rows(&b[1], n, &m) < 0 ||
        take(args[0], &b[0], 0, 0, n * m * nv, "a") < 0 ||
        take(args[2], &b[2], 0, 0, n * nv, "offset") < 0 ||
        take_flags(args[4], &b[4], 0, n * nv, "held") < 0 ||
        take(args[7], &b[6], 0, 1, n * nv, "out") < 0)
        goto done;
    {
        const double *a = D(b[0]), *e = D(b[1]), *offset = D(b[2]), *w = D(b[3]);
        const double *damping = D(b[5]);
        const unsigned char *held = (const unsigned char *)b[4].view.buf;
        double *out = D(b[6]);
        const int mi = (int)m, nvi = (int)nv;
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t k = 0; k < n; k++)
            lm_solve(a + mi * nvi * k, e + mi * k, mi, nvi, offset + nvi * k, w, held + nvi * k,
                     damping[k], eta2, out + nvi * k);
        Py_END_ALLOW_THREADS
    }
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(b, 7);
    return result;
}

/* task_step(a, e, w, held, out): a (n, m, nv), e (n, m), w (nv,), held (n, nv) bool;
 * written out (n, nv): the step of least W-norm of polish. */
static PyObject *py_task_step(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 5) {
        PyErr_SetString(PyExc_TypeError, "task_step takes 5 arguments");
        return NULL;
    }
    Buf b[5]; /* a, e, w, held, out */
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    if (take(args[2], &b[2], 0, 0, -1, "w") < 0) goto done;
    const Py_ssize_t nv = ITEMS(b[2]);
    if (check_nv(nv) < 0 || take(args[4], &b[4], 0, 1, -1, "out") < 0) goto done;
    const Py_ssize_t n = ITEMS(b[4]) / nv;
    Py_ssize_t m;
    if (n * nv != ITEMS(b[4])) {
        PyErr_SetString(PyExc_ValueError, "out: expected (n, nv)");
        goto done;
    }
    if (take(args[1], &b[1], 0, 0, -1, "e") < 0 || task_rows(&b[1], n, &m) < 0 ||
        take(args[0], &b[0], 0, 0, n * m * nv, "a") < 0 ||
        take_flags(args[3], &b[3], 0, n * nv, "held") < 0)
        goto done;
    {
        const double *a = D(b[0]), *e = D(b[1]), *w = D(b[2]);
        const unsigned char *held = (const unsigned char *)b[3].view.buf;
        double *out = D(b[4]);
        const int mi = (int)m, nvi = (int)nv;
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t k = 0; k < n; k++)
            task_solve(a + mi * nvi * k, e + mi * k, mi, nvi, w, held + nvi * k, out + nvi * k);
        Py_END_ALLOW_THREADS
    }
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(b, 5);
    return result;
}

/* held(q, dq, lower, upper, slack, out): q, dq (n, nv), lower, upper (nv,); written out
 * (n, nv) bool: the joints within slack of a limit whose step points outward. */
static PyObject *py_held(PyObject *self, PyObject *const *args, Py_ssize_t nargs) {
    (void)self;
    if (nargs != 6) {
        PyErr_SetString(PyExc_TypeError, "held takes 6 arguments");
        return NULL;
    }
    Buf b[5]; /* q, dq, lower, upper, out */
    memset(b, 0, sizeof b);
    PyObject *result = NULL;
    const double slack = PyFloat_AsDouble(args[4]);
    if (slack == -1.0 && PyErr_Occurred()) return NULL;
    if (take(args[2], &b[2], 0, 0, -1, "lower") < 0) goto done;
    const Py_ssize_t nv = ITEMS(b[2]);
    if (check_nv(nv) < 0 || take(args[0], &b[0], 0, 0, -1, "q") < 0) goto done;
    const Py_ssize_t n = ITEMS(b[0]) / nv;
    if (n * nv != ITEMS(b[0])) {
        PyErr_SetString(PyExc_ValueError, "q: expected (n, nv)");
        goto done;
    }
    if (take(args[1], &b[1], 0, 0, n * nv, "dq") < 0 ||
        take(args[3], &b[3], 0, 0, nv, "upper") < 0 ||
        take_flags(args[5], &b[4], 1, n * nv, "out") < 0)
        goto done;
    {
        const double *q = D(b[0]), *dq = D(b[1]), *lower = D(b[2]), *upper = D(b[3]);
        unsigned char *out = (unsigned char *)b[4].view.buf;
        const int nvi = (int)nv;
        for (Py_ssize_t k = 0; k < n; k++)
            held_joints(q + nvi * k, dq + nvi * k, lower, upper, nvi, slack, out + nvi * k);
    }
    Py_INCREF(Py_None);
    result = Py_None;
done:
    release(b, 5);
    return result;
}

#define FAST(name, fn, doc) {name, (PyCFunction)(void (*)(void))fn, METH_FASTCALL, doc}

static PyMethodDef methods[] = {
    FAST("frame", py_frame, "frame(oMi, joint, placement, out): rigid endpoint frames."),
    FAST("pick", py_pick,
         "pick(bent, frames_d, frames_r, end, oD, oMi, frames, placements): each row's "
         "deflected or rigid chain."),
    FAST("task", py_task,
         "task(frames, end, jac, rows, position, pitch, length, axis, up, e, a, endpoint, now, "
         "frame, jac_out): task errors and Jacobian rows."),
    FAST("lm_iteration", py_lm_iteration,
         "lm_iteration(frames, end, jac, rows, position, pitch, length, axis, up, q, q_prev, "
         "q_ref, w, damping, merit, iterations, lower, upper, settings, next, e, a, endpoint, "
         "now, final, frame, jac_out) -> count: one least-squares iteration."),
    FAST("polish", py_polish,
         "polish(e, a, rows, q, w, lower, upper, iterations, length, settings, near, next) -> "
         "count: one task-only step."),
    FAST("errors", py_errors,
         "errors(e, q, lower, upper, length, settings, position, pitch, met, at_limit): task "
         "errors, and the joints on a limit."),
    FAST("lm_step", py_lm_step,
         "lm_step(a, e, offset, w, held, damping, eta2, out): Levenberg-Marquardt steps."),
    FAST("task_step", py_task_step, "task_step(a, e, w, held, out): least W-norm task steps."),
    FAST("held", py_held, "held(q, dq, lower, upper, slack, out): joints held on a limit."),
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "boomkit._targets",
    "The endpoint-target solver's iterations (see boomkit/_targets.c).", -1, methods,
    NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__targets(void) { return boomkit_module(&module); }
