# The first-order filter of the C core (dynamics.h) over series and columns, and the two
# one-pass kernels of the tau search (aspifmu.tau_search): the Gram matrix of filtered
# columns, accumulated block by block without forming them, and the residual with its
# derivative in log tau for given weights. Included by _core.pyx.

cimport scipy.linalg.cython_blas as cython_blas
from libc.float cimport DBL_MIN

# Rows of the filtered block handed to BLAS at a time (a block of 16 columns is 256 KB,
# within the L2 cache), and samples of the partial sums of the slope kernel.
cdef enum:
    GRAM_BLOCK = 2048
    MAX_GRAM_COLUMNS = 64


cdef inline double _sensitivity_step(FirstOrderStep k, double z, double y, double u) noexcept nogil:
    """One step of z = dy/d(decay) along y <- decay y + (1 - decay) u (first_order_step):
    z <- decay z + (y - u)."""
    return k.decay * z + (y - u)


def step_coefficients(double h, double tau):
    """(decay, gain) = (e^{-h/tau}, 1 - e^{-h/tau}) from first_order_coefficients."""
    cdef FirstOrderStep k = first_order_coefficients(h, tau)
    return k.decay, k.gain


def filter_first_order(double h, double tau, double x0, u):
    """first_order_filter of one series: y[0] = x0, y[i] = decay y[i-1] + gain u[i-1]."""
    cdef const double[::1] uin = _vector(u, "u")
    out = np.empty(uin.shape[0], dtype=np.float64)
    cdef double[::1] y = out
    if uin.shape[0] > 0:
        with nogil:
            first_order_filter(h, tau, x0, &uin[0], &y[0], <long>uin.shape[0])
    return out


def filter_columns(double h, double tau, double x0, U, out=None):
    """first_order_filter applied to every column of U (n, k), each from y[0] = x0.
    Returns a new (n, k) Fortran-order array, or writes into out (an F-contiguous
    float64 (n, k) array, e.g. the first columns of a larger F-order work matrix)."""
    cdef cnp.ndarray A = np.asfortranarray(U, dtype=np.float64)
    if A.ndim != 2:
        raise ValueError(f"U: expected a 2-D array, got shape {(<object>A).shape}")
    cdef const double[::1, :] src = A
    cdef Py_ssize_t j, n = src.shape[0], m = src.shape[1]
    if out is None:
        out = np.empty((n, m), dtype=np.float64, order="F")
    elif out.shape != (n, m):
        raise ValueError(f"out: shape {out.shape}, expected {(n, m)}")
    cdef double[::1, :] Y = out
    if n > 0:
        with nogil:
            for j in range(m):
                first_order_filter(h, tau, x0, &src[0, j], &Y[0, j], <long>n)
    return out


def decay_series(double h, double tau, Py_ssize_t n):
    """Free response of the filter from x0 = 1: y[i] = e^{-i h/tau} (first_order_filter on u = 0)."""
    u = np.zeros(n, dtype=np.float64)
    return filter_first_order(h, tau, 1.0, u)


cdef tuple _columns_and_target(U, x):
    """U as a 2-D float64 array (any strides) and x as a series of its length."""
    cdef cnp.ndarray A = np.asarray(U, dtype=np.float64)
    if A.ndim != 2:
        raise ValueError(f"U: expected a 2-D array, got shape {(<object>A).shape}")
    b = _vector(x, "x")
    if b.shape[0] != A.shape[0]:
        raise ValueError(f"x: {b.shape[0]} samples, expected {A.shape[0]} (one per row of U)")
    return A, b


def filter_gram(double h, double tau, U, x):
    """The Gram matrix Z^T Z of Z = [G[U] | e^{-t/tau} | x] (n, k + 2), Z never formed.

    G[U]: first_order_filter of every column of U (n, k) from 0; e^{-t/tau}: its free
    response from 1 (decay_series, flushed to 0 below DBL_MIN, where it no longer
    counts and subnormal arithmetic would be slow); x: a series taken as it is. The rows
    are filtered a block at a time into a buffer that BLAS dsyrk accumulates, one pass
    over U. Returns the symmetric (k + 2, k + 2) matrix."""
    A, b = _columns_and_target(U, x)
    cdef const double[:, :] src = A
    cdef const double[::1] target = b
    cdef Py_ssize_t n = src.shape[0], q = src.shape[1], i, j, row, rows
    if q > MAX_GRAM_COLUMNS - 2:
        raise ValueError(f"U: {q} columns exceed the {MAX_GRAM_COLUMNS - 2} this kernel holds")
    cdef int p = <int>(q + 2), kk
    cdef FirstOrderStep k = first_order_coefficients(h, tau)
    # the block row by row: column i of a (p, GRAM_BLOCK) Fortran-order matrix is row i of Z
    block_arr = np.empty((p, GRAM_BLOCK), dtype=np.float64, order="F")
    gram_arr = np.zeros((p, p), dtype=np.float64, order="F")
    cdef double[::1, :] blk = block_arr
    cdef double[::1, :] W = gram_arr
    cdef double *z
    cdef double y[MAX_GRAM_COLUMNS]
    cdef double decay = 1.0, one = 1.0
    cdef char uplo = b'U', trans = b'N'
    for j in range(q):
        y[j] = 0.0
    with nogil:
        row = 0
        while row < n:
            rows = min(<Py_ssize_t>GRAM_BLOCK, n - row)
            for i in range(rows):
                z = &blk[0, i]
                for j in range(q):
                    z[j] = y[j]
                    y[j] = first_order_step(k, y[j], src[row + i, j])
                z[q] = decay
                z[q + 1] = target[row + i]
                decay = first_order_step(k, decay, 0.0)
                if decay < DBL_MIN:
                    decay = 0.0
            kk = <int>rows
            cython_blas.dsyrk(&uplo, &trans, &p, &kk, &one, &blk[0, 0], &p, &one,
                              &W[0, 0], &p)
            row += rows
        for i in range(p):
            for j in range(i):
                W[i, j] = W[j, i]
    return gram_arr


def filter_residual_slope(double h, double tau, U, w, double c, x):
    """(r . r, r . dr/ds) of the residual r = G[U w] + c e^{-t/tau} - x and its
    derivative in s = log tau, in one pass over U (n, k) for the weights w (k).

    G: first_order_filter from 0; with a = e^{-h/tau}, da/ds = a h/tau, the filtered
    series' derivative is z da/ds with z = dG/da from _sensitivity_step, and
    d(a^i)/ds = i a^i h/tau. Sums are formed per block of samples and then added."""
    A, b = _columns_and_target(U, x)
    cdef const double[:, :] src = A
    cdef const double[::1] target = b
    cdef const double[::1] wv = _vector(w, "w")
    cdef Py_ssize_t n = src.shape[0], q = src.shape[1], i, j, start, stop
    if wv.shape[0] != q:
        raise ValueError(f"w: {wv.shape[0]} weights, expected {q} (one per column of U)")
    cdef FirstOrderStep k = first_order_coefficients(h, tau)
    cdef double da_ds = k.decay * h / tau, step_ds = h / tau
    cdef double yv = 0.0, z = 0.0, decay = 1.0, u, r, dr, rr = 0.0, rdr = 0.0, brr, brdr
    with nogil:
        start = 0
        while start < n:
            stop = min(start + <Py_ssize_t>GRAM_BLOCK, n)
            brr = 0.0
            brdr = 0.0
            for i in range(start, stop):
                u = 0.0
                for j in range(q):
                    u = u + src[i, j] * wv[j]
                r = yv + c * decay - target[i]
                dr = da_ds * z + c * (i * step_ds) * decay
                brr = brr + r * r
                brdr = brdr + r * dr
                z = _sensitivity_step(k, z, yv, u)
                yv = first_order_step(k, yv, u)
                decay = first_order_step(k, decay, 0.0)
                if decay < DBL_MIN:
                    decay = 0.0
            rr = rr + brr
            rdr = rdr + brdr
            start = stop
    return rr, rdr
