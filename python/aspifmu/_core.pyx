# cython: language_level=3
"""Thin binding of the C core in fmu_src/sources/ (the same files the FMUs compile).

Arrays in, arrays out: every loop runs here in Cython over the C functions, and every
equation lives in the C core; nothing here computes model mathematics of its own, except
the derivative of the filter step in its decay factor that the tau search needs
(_filters.pxi, included below).
Memories always start at 0 (the paper's initial state) unless stated otherwise.

Parameters are passed as `AspiParamsStruct` objects wrapping the C struct AspiParams. One
is not validated on construction (aspifmu.params.AspiParameters does that, by calling
`AspiParamsStruct.check`), so that operators with arbitrary-sign weights, such as the PI inverse,
can be evaluated with the same code; only the capacities are enforced here, since they
protect the fixed-size C arrays.
"""
import numpy as np
cimport numpy as cnp

cnp.import_array()

cdef extern from "aspi_params.h":
    enum:
        ASPI_MAX_PLAY
        ASPI_MAX_SHIFT
    ctypedef struct AspiParams:
        int nPlay
        int nShift
        double p0
        double p[ASPI_MAX_PLAY]
        double r[ASPI_MAX_PLAY]
        double q[ASPI_MAX_SHIFT]
        double c[ASPI_MAX_SHIFT]
        double g1
        double g2
        double R1
    int aspi_params_check(const AspiParams *prm, char *msg, size_t msg_size) nogil
    void aspi_params_paper(AspiParams *prm) nogil

cdef extern from "hysteresis.h":
    ctypedef struct AspiMemory:
        double w[ASPI_MAX_PLAY]
        double s[ASPI_MAX_SHIFT]
        double v
    double aspi_play(double w, double v, double r) nogil
    double aspi_stop(double v, double r) nogil
    void aspi_memory_reset(AspiMemory *mem) nogil
    double aspi_eval(const AspiParams *prm, const AspiMemory *mem, double v) nogil
    double aspi_eval_shift_part(const AspiParams *prm, const AspiMemory *mem, double v) nogil
    double aspi_commit(const AspiParams *prm, AspiMemory *mem, double v) nogil
    int aspi_regressors(const AspiParams *prm, const AspiMemory *mem, double v, double *out) nogil

cdef extern from "inverse.h":
    enum:
        ASPI_INVERSE_MAX_ITER
    ctypedef enum AspiInverseStatus:
        ASPI_INV_EXACT
        ASPI_INV_BELOW
        ASPI_INV_ABOVE
        ASPI_INV_NOT_CONVERGED
    ctypedef struct AspiInverseResult:
        double v
        double residual
        int iterations
        AspiInverseStatus status
    void aspi_pi_inverse(const AspiParams *prm, double *p0_inv, double *p_inv, double *r_inv) nogil
    AspiInverseResult aspi_inverse_step(const AspiParams *prm, AspiMemory *mem,
                                        double ud, double v_min, double v_max) nogil

cdef extern from "dynamics.h":
    ctypedef struct FirstOrderStep:
        double decay
        double gain
    FirstOrderStep first_order_coefficients(double h, double tau) nogil
    double first_order_step(FirstOrderStep k, double x, double u) nogil
    void first_order_filter(double h, double tau, double x0, const double *u, double *y,
                            long n) nogil

cdef extern from "chatter.h":
    enum:
        CHATTER_WINDOW
    double CHATTER_ON
    ctypedef struct ChatterMonitor:
        int chattering
        int episodes
    void chatter_reset(ChatterMonitor *m) nogil
    int chatter_update(ChatterMonitor *m, double v, double range, double *value) nogil
    double chatter_value(const ChatterMonitor *m, double range) nogil
    double chatter_dv_rms(const ChatterMonitor *m) nogil

MAX_PLAY = ASPI_MAX_PLAY
MAX_SHIFT = ASPI_MAX_SHIFT
INVERSE_MAX_ITER = ASPI_INVERSE_MAX_ITER
INV_EXACT = <int>ASPI_INV_EXACT
INV_BELOW = <int>ASPI_INV_BELOW
INV_ABOVE = <int>ASPI_INV_ABOVE
INV_NOT_CONVERGED = <int>ASPI_INV_NOT_CONVERGED


cdef cnp.ndarray _vector(x, str name):
    """x as a fresh-or-shared contiguous float64 1-D array (0-d becomes length 1)."""
    a = np.ascontiguousarray(x, dtype=np.float64)
    if a.ndim == 0:
        a = a.reshape(1)
    if a.ndim != 1:
        raise ValueError(f"{name}: expected a 1-D array, got shape {a.shape}")
    return a


cdef int _fill_operators(double *dst, object values, int capacity, str name) except -1:
    cdef const double[::1] a = _vector(values, name)
    cdef Py_ssize_t i
    if a.shape[0] > capacity:
        raise ValueError(f"{name}: {a.shape[0]} entries exceed the capacity of {capacity}")
    for i in range(a.shape[0]):
        dst[i] = a[i]
    return <int>a.shape[0]


cdef class AspiParamsStruct:
    """The C parameter struct AspiParams of an ASPI model. Not validated: see check()."""
    cdef AspiParams prm

    def __cinit__(self, double p0=1.0, p=(), r=(), q=(), c=(), double g1=0.0, double g2=0.0,
                  double R1=1.0):
        cdef int n_p, n_r, n_q, n_c
        n_p = _fill_operators(self.prm.p, p, ASPI_MAX_PLAY, "p")
        n_r = _fill_operators(self.prm.r, r, ASPI_MAX_PLAY, "r")
        if n_p != n_r:
            raise ValueError(f"r: {n_r} thresholds for {n_p} play weights p")
        n_q = _fill_operators(self.prm.q, q, ASPI_MAX_SHIFT, "q")
        n_c = _fill_operators(self.prm.c, c, ASPI_MAX_SHIFT, "c")
        if n_q != n_c:
            raise ValueError(f"c: {n_c} slopes for {n_q} shift weights q")
        self.prm.nPlay = n_p
        self.prm.nShift = n_q
        self.prm.p0 = p0
        self.prm.g1 = g1
        self.prm.g2 = g2
        self.prm.R1 = R1

    @staticmethod
    def paper():
        """The identified actuator of the paper, as filled in by aspi_params_paper()."""
        cdef AspiParamsStruct m = AspiParamsStruct()
        aspi_params_paper(&m.prm)
        return m

    def check(self):
        """None when valid, else aspi_params_check's message (starts with the FMU variable)."""
        cdef char msg[512]
        msg[0] = 0
        if aspi_params_check(&self.prm, msg, sizeof(msg)) == 0:
            return None
        text = msg.decode("utf-8", "replace")
        return text if text else "invalid parameters (aspi_params_check gave no message)"

    def fields(self):
        """dict p0, p, r, q, c, g1, g2, R1 (arrays as numpy float64)."""
        cdef int n = self.prm.nPlay, m = self.prm.nShift
        return {
            "p0": self.prm.p0,
            "p": np.array([self.prm.p[i] for i in range(n)], dtype=np.float64),
            "r": np.array([self.prm.r[i] for i in range(n)], dtype=np.float64),
            "q": np.array([self.prm.q[j] for j in range(m)], dtype=np.float64),
            "c": np.array([self.prm.c[j] for j in range(m)], dtype=np.float64),
            "g1": self.prm.g1, "g2": self.prm.g2, "R1": self.prm.R1,
        }

    @property
    def n_play(self):
        return self.prm.nPlay

    @property
    def n_shift(self):
        return self.prm.nShift

    @property
    def n_regressors(self):
        """Columns of regressors(): [v, F_r1..F_rn, Psi_c1..Psi_cm, -v^2, 1]."""
        return 1 + self.prm.nPlay + self.prm.nShift + 2


def hysteresis(AspiParamsStruct params, v):
    """Pi[v] sample by sample (aspi_commit), memories from 0."""
    cdef const double[::1] vin = _vector(v, "v")
    cdef Py_ssize_t k, n = vin.shape[0]
    out = np.empty(n, dtype=np.float64)
    cdef double[::1] u = out
    cdef AspiMemory mem
    aspi_memory_reset(&mem)
    with nogil:
        for k in range(n):
            u[k] = aspi_commit(&params.prm, &mem, vin[k])
    return out


def shift_part(AspiParamsStruct params, v):
    """H[v] sample by sample: aspi_eval_shift_part at v with the memory of the previous
    sample (= its value after the move to v), then commit."""
    cdef const double[::1] vin = _vector(v, "v")
    cdef Py_ssize_t k, n = vin.shape[0]
    out = np.empty(n, dtype=np.float64)
    cdef double[::1] h = out
    cdef AspiMemory mem
    aspi_memory_reset(&mem)
    with nogil:
        for k in range(n):
            h[k] = aspi_eval_shift_part(&params.prm, &mem, vin[k])
            aspi_commit(&params.prm, &mem, vin[k])
    return out


def inverse(AspiParamsStruct params, ud, double v_min, double v_max):
    """v[k] = Pi^-1[ud][k] by aspi_inverse_step (solve on [v_min, v_max], then commit).

    Returns (v, residual, status, iterations): residual = Pi_k(v) - ud, status one of
    INV_EXACT, INV_BELOW, INV_ABOVE, INV_NOT_CONVERGED (int8), iterations int32."""
    cdef const double[::1] target = _vector(ud, "ud")
    cdef Py_ssize_t k, n = target.shape[0]
    v_out = np.empty(n, dtype=np.float64)
    res_out = np.empty(n, dtype=np.float64)
    status_out = np.empty(n, dtype=np.int8)
    iter_out = np.empty(n, dtype=np.int32)
    cdef double[::1] v = v_out
    cdef double[::1] res = res_out
    cdef cnp.int8_t[::1] status = status_out
    cdef cnp.int32_t[::1] iters = iter_out
    cdef AspiMemory mem
    cdef AspiInverseResult r
    aspi_memory_reset(&mem)
    with nogil:
        for k in range(n):
            r = aspi_inverse_step(&params.prm, &mem, target[k], v_min, v_max)
            v[k] = r.v
            res[k] = r.residual
            status[k] = <cnp.int8_t>r.status
            iters[k] = r.iterations
    return v_out, res_out, status_out, iter_out


def regressors(AspiParamsStruct params, v):
    """Regressor matrix (n, 1 + nPlay + nShift + 2), rows from aspi_regressors after each
    commit: [v, F_r1..F_rn, Psi_c1..Psi_cm, -v^2, 1]. Column-major (Fortran order),
    which is what LAPACK and the column filter want."""
    cdef const double[::1] vin = _vector(v, "v")
    cdef Py_ssize_t k, j, n = vin.shape[0]
    cdef int ncol = 1 + params.prm.nPlay + params.prm.nShift + 2
    out = np.empty((n, ncol), dtype=np.float64, order="F")
    cdef double[::1, :] C = out
    cdef double row[1 + ASPI_MAX_PLAY + ASPI_MAX_SHIFT + 2]
    cdef AspiMemory mem
    aspi_memory_reset(&mem)
    with nogil:
        for k in range(n):
            aspi_commit(&params.prm, &mem, vin[k])
            aspi_regressors(&params.prm, &mem, vin[k], row)
            for j in range(ncol):
                C[k, j] = row[j]
    return out


def pi_operator(double p0, p, r, v):
    """P[v] = p0 v + sum p_i F_{r_i}[v] for weights of any sign (e.g. the PI inverse
    p0_inv, p_inv, r_inv of pi_inverse), memories from 0; evaluated by aspi_commit on a
    model without shifts (g1 = g2 = 0, so H = 0)."""
    return hysteresis(AspiParamsStruct(p0, p, r, (), (), 0.0, 0.0, 1.0), v)


def play_series(r, v):
    """F_{r_i}[v] for each threshold (aspi_play, memories from 0): shape (n, len(r))."""
    cdef const double[::1] rr = _vector(r, "r")
    cdef const double[::1] vin = _vector(v, "v")
    cdef Py_ssize_t k, i, n = vin.shape[0], m = rr.shape[0]
    out = np.empty((n, m), dtype=np.float64, order="F")
    cdef double[::1, :] F = out
    cdef double w
    with nogil:
        for i in range(m):
            w = 0.0
            for k in range(n):
                w = aspi_play(w, vin[k], rr[i])
                F[k, i] = w
    return out


def stop_series(r, v):
    """Stop operators E_{r_i}[v] = (I - F_{r_i})[v], memories from 0, by the recursion
    e_k = aspi_stop(v_k - v_{k-1} + e_{k-1}, r) with v_{-1} = e_{-1} = 0: shape (n, len(r))."""
    cdef const double[::1] rr = _vector(r, "r")
    cdef const double[::1] vin = _vector(v, "v")
    cdef Py_ssize_t k, i, n = vin.shape[0], m = rr.shape[0]
    out = np.empty((n, m), dtype=np.float64, order="F")
    cdef double[::1, :] E = out
    cdef double e, vprev
    with nogil:
        for i in range(m):
            e = 0.0
            vprev = 0.0
            for k in range(n):
                e = aspi_stop(vin[k] - vprev + e, rr[i])
                vprev = vin[k]
                E[k, i] = e
    return out


def pi_inverse(AspiParamsStruct params):
    """(p0_inv, p_inv, r_inv) of the Krejci-Kuhnen inverse of the PI part (aspi_pi_inverse)."""
    cdef int n = params.prm.nPlay
    cdef double p0_inv = 0.0
    cdef double p_inv[ASPI_MAX_PLAY]
    cdef double r_inv[ASPI_MAX_PLAY]
    aspi_pi_inverse(&params.prm, &p0_inv, p_inv, r_inv)
    return (p0_inv,
            np.array([p_inv[i] for i in range(n)], dtype=np.float64),
            np.array([r_inv[i] for i in range(n)], dtype=np.float64))


def chatter_series(v, double v_min, double v_max):
    """The controller's chatter monitor (chatter.h) run over a command sequence v (A, one
    value per step, within [v_min, v_max]). Returns (chatter, dv_rms, begins): the measure and
    the rms of dv per step after each command, and whether an episode began there."""
    cdef cnp.ndarray[cnp.float64_t, ndim=1] vv = np.ascontiguousarray(v, dtype=np.float64)
    cdef Py_ssize_t n = vv.shape[0], k
    cdef double span = v_max - v_min
    if not span > 0:
        raise ValueError(f"v_max = {v_max}: must be > v_min = {v_min}")
    if n and not (np.min(vv) >= v_min and np.max(vv) <= v_max):
        raise ValueError(f"v: the commands must lie in [v_min, v_max] = [{v_min}, {v_max}]")
    cdef cnp.ndarray[cnp.float64_t, ndim=1] c = np.empty(n)
    cdef cnp.ndarray[cnp.float64_t, ndim=1] rms = np.empty(n)
    cdef cnp.ndarray[cnp.uint8_t, ndim=1] begins = np.zeros(n, dtype=np.uint8)
    cdef ChatterMonitor m
    chatter_reset(&m)
    with nogil:
        for k in range(n):
            begins[k] = chatter_update(&m, vv[k], span, &c[k])
            rms[k] = chatter_dv_rms(&m)
    return c, rms, begins.astype(bool)


CHATTER_STEPS = CHATTER_WINDOW          # memory of the averages and warm-up, in steps
CHATTER_THRESHOLD = CHATTER_ON          # chatter at which a warning episode begins


include "_filters.pxi"


def __getattr__(name):
    # PEP 562: the struct's old name still resolves, with a warning
    if name == "Model":
        import warnings
        warnings.warn("aspifmu._core.Model is deprecated; use aspifmu._core.AspiParamsStruct",
                      DeprecationWarning, stacklevel=2)
        return AspiParamsStruct
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
