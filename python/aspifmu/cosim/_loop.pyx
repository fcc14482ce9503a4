# cython: language_level=3, boundscheck=False, wraparound=False, cdivision=True
"""The compiled stepping loop: every macro step of Gauss-Seidel or Jacobi, with rollback,
in C, calling the FMUs' fmi2 functions through the addresses ``aspifmu.cosim.compiled``
hands over. It does exactly what ``aspifmu.cosim.stepping.run_steps`` does, in the same
order with the same arithmetic, so the two give bit-identical results. It returns to
Python for a status above fmi2Warning (``run`` returns the error's place) and, with the
GIL, every ``tick_every`` steps for the progress bar and Ctrl-C.
"""
from libc.stdint cimport int32_t
from libc.stdlib cimport calloc, free
from libc.string cimport memcpy

cdef extern from "_clock.h" nogil:
    double aspi_now()
    void aspi_wait_until(double t, double spin)
    long aspi_set_timer_slack(long ns)

cdef extern from "_fmi3_shim.h" nogil:
    int aspi_fmi3_do_step(void*, double, double, int)
    int aspi_fmi3_set_real(void*, const unsigned int*, size_t, const double*)
    int aspi_fmi3_get_real(void*, const unsigned int*, size_t, double*)
    int aspi_fmi3_set_integer(void*, const unsigned int*, size_t, const int*)
    int aspi_fmi3_get_integer(void*, const unsigned int*, size_t, int*)
    int aspi_fmi3_set_boolean(void*, const unsigned int*, size_t, const int*)
    int aspi_fmi3_get_boolean(void*, const unsigned int*, size_t, int*)
    int aspi_fmi3_get_state(void*, void**)
    int aspi_fmi3_set_state(void*, void*)
    int aspi_fmi3_free_state(void*, void**)

ctypedef int (*do_step_fn)(void*, double, double, int) noexcept nogil
ctypedef int (*set_real_fn)(void*, const unsigned int*, size_t, const double*) noexcept nogil
ctypedef int (*set_int_fn)(void*, const unsigned int*, size_t, const int*) noexcept nogil
ctypedef int (*get_real_fn)(void*, const unsigned int*, size_t, double*) noexcept nogil
ctypedef int (*get_int_fn)(void*, const unsigned int*, size_t, int*) noexcept nogil
ctypedef int (*get_state_fn)(void*, void**) noexcept nogil
ctypedef int (*set_state_fn)(void*, void*) noexcept nogil

# where an error happened (Ctx.err_kind), in the order of _KINDS
cdef enum:
    K_SET, K_GET, K_DO_STEP, K_GET_STATE, K_SET_STATE, K_EXHAUSTED
_KINDS = ("set", "get", "fmi2DoStep", "fmi2GetFMUstate", "fmi2SetFMUstate", "exhausted")


def fmi3_shims():
    """Addresses of the fmi2-signature functions of _fmi3_shim.h, by the fmi2 function each
    stands for: both loops call an FMI 3.0 instance through them (aspifmu.cosim.fmu3)."""
    return {"fmi2DoStep": <size_t>&aspi_fmi3_do_step,
            "fmi2SetReal": <size_t>&aspi_fmi3_set_real, "fmi2GetReal": <size_t>&aspi_fmi3_get_real,
            "fmi2SetInteger": <size_t>&aspi_fmi3_set_integer,
            "fmi2GetInteger": <size_t>&aspi_fmi3_get_integer,
            "fmi2SetBoolean": <size_t>&aspi_fmi3_set_boolean,
            "fmi2GetBoolean": <size_t>&aspi_fmi3_get_boolean,
            "fmi2GetFMUstate": <size_t>&aspi_fmi3_get_state, "fmi2SetFMUstate": <size_t>&aspi_fmi3_set_state,
            "fmi2FreeFMUstate": <size_t>&aspi_fmi3_free_state}

# sweep results
cdef enum:
    R_ERROR = -1
    R_OK = 0
    R_DISCARD = 1


cdef struct Batch:
    void* fn
    int real               # fmi2Real, else fmi2Integer/fmi2Boolean (int)
    const unsigned int* vr
    size_t n
    const Py_ssize_t* slots
    int contiguous         # slots[j] == slots[0] + j for every j


cdef struct Ctx:
    int m                  # instances, in stepping order
    void** comp
    do_step_fn* do_step
    get_state_fn* get_state
    set_state_fn* set_state
    void*** states         # states[i][level]
    Batch* sets
    Batch* gets
    const Py_ssize_t* set_lo
    const Py_ssize_t* set_hi
    const Py_ssize_t* get_lo
    const Py_ssize_t* get_hi
    double* vals
    Py_ssize_t nslots
    double* saved          # (max_retries + 1) * nslots
    double* dbuf
    int* ibuf
    int jacobi
    int rollback
    int max_retries
    int no_prior
    long retries
    long substeps
    # doStep wall times (timing on): do_step_time[i * n + k] for macro step k
    int timing
    Py_ssize_t n
    Py_ssize_t k
    double* do_step_time
    # the error (R_ERROR) or the failed rollback
    int err_kind
    int err_inst
    Py_ssize_t err_batch
    int err_status
    double err_t
    double err_h
    int discard_inst


cdef inline int _error(Ctx* c, int kind, int inst, Py_ssize_t batch, int status,
                       double t, double hh) noexcept nogil:
    c.err_kind = kind
    c.err_inst = inst
    c.err_batch = batch
    c.err_status = status
    c.err_t = t
    c.err_h = hh
    return R_ERROR


cdef inline int _set(Ctx* c, Py_ssize_t b, void* comp) noexcept nogil:
    cdef Batch* x = &c.sets[b]
    cdef size_t j
    if x.real:
        for j in range(x.n):
            c.dbuf[j] = c.vals[x.slots[j]]
        return (<set_real_fn>x.fn)(comp, x.vr, x.n, c.dbuf)
    for j in range(x.n):
        c.ibuf[j] = <int>c.vals[x.slots[j]]   # truncation, as numpy's float->int32 cast
    return (<set_int_fn>x.fn)(comp, x.vr, x.n, c.ibuf)


cdef inline int _get(Ctx* c, Py_ssize_t b, void* comp) noexcept nogil:
    cdef Batch* x = &c.gets[b]
    cdef size_t j
    cdef int st
    if x.real:
        if x.contiguous:   # the slots are x.slots[0], x.slots[0] + 1, ...: read in place
            return (<get_real_fn>x.fn)(comp, x.vr, x.n, c.vals + x.slots[0])
        st = (<get_real_fn>x.fn)(comp, x.vr, x.n, c.dbuf)
        if st <= 1:
            for j in range(x.n):
                c.vals[x.slots[j]] = c.dbuf[j]
        return st
    st = (<get_int_fn>x.fn)(comp, x.vr, x.n, c.ibuf)
    if st <= 1:
        for j in range(x.n):
            c.vals[x.slots[j]] = c.ibuf[j]
    return st


cdef int _sweep_group(Ctx* c, int lo, int hi, double t, double hh) noexcept nogil:
    cdef int i, st
    cdef Py_ssize_t b
    cdef double w
    for i in range(lo, hi):
        for b in range(c.set_lo[i], c.set_hi[i]):
            st = _set(c, b, c.comp[i])
            if st > 1:
                return _error(c, K_SET, i, b, st, t, hh)
    for i in range(lo, hi):
        if c.timing:
            w = aspi_now()
            st = c.do_step[i](c.comp[i], t, hh, c.no_prior)
            c.do_step_time[i * c.n + c.k] += aspi_now() - w
        else:
            st = c.do_step[i](c.comp[i], t, hh, c.no_prior)
        if st > 1:
            if st == 2 and c.rollback:
                c.discard_inst = i
                return R_DISCARD
            return _error(c, K_DO_STEP, i, -1, st, t, hh)
    for i in range(lo, hi):
        for b in range(c.get_lo[i], c.get_hi[i]):
            st = _get(c, b, c.comp[i])
            if st > 1:
                return _error(c, K_GET, i, b, st, t + hh, hh)
    return R_OK


cdef int _sweep(Ctx* c, double t, double hh) noexcept nogil:
    """One sweep over [t, t + hh) with the current slot values."""
    cdef int i, r
    if c.jacobi:
        return _sweep_group(c, 0, c.m, t, hh)
    for i in range(c.m):
        r = _sweep_group(c, i, i + 1, t, hh)
        if r != R_OK:
            return r
    return R_OK


cdef int _save(Ctx* c, int level, double t) noexcept nogil:
    cdef int i, st
    for i in range(c.m):
        st = c.get_state[i](c.comp[i], &c.states[i][level])
        if st > 1:
            return _error(c, K_GET_STATE, i, -1, st, t, 0.0)
    memcpy(c.saved + level * c.nslots, c.vals, c.nslots * sizeof(double))
    return R_OK


cdef int _restore(Ctx* c, int level, double t) noexcept nogil:
    cdef int i, st
    for i in range(c.m):
        st = c.set_state[i](c.comp[i], c.states[i][level])
        if st > 1:
            return _error(c, K_SET_STATE, i, -1, st, t, 0.0)
    memcpy(c.vals, c.saved + level * c.nslots, c.nslots * sizeof(double))
    return R_OK


cdef int _refine(Ctx* c, double t, double hh, int level) noexcept nogil:
    """Redo [t, t + hh) as two halves, each halved again on discard."""
    cdef int j, r
    cdef double half, ts
    if level > c.max_retries:
        c.err_t = t
        c.err_h = hh
        return R_DISCARD
    half = hh / 2
    for j in range(2):
        ts = t + j * half
        r = _save(c, level, ts)
        if r != R_OK:
            return r
        c.substeps += 1
        r = _sweep(c, ts, half)
        if r == R_DISCARD:
            c.retries += 1
            r = _restore(c, level, ts)
            if r != R_OK:
                return r
            r = _refine(c, ts, half, level + 1)
        if r != R_OK:
            return r
    return R_OK


cdef int _macro_step(Ctx* c, double t, double h) noexcept nogil:
    cdef int r, first
    if not c.rollback:
        return _sweep(c, t, h)
    r = _save(c, 0, t)
    if r != R_OK:
        return r
    r = _sweep(c, t, h)
    if r == R_DISCARD:
        first = c.discard_inst
        c.retries += 1
        r = _restore(c, 0, t)
        if r != R_OK:
            return r
        r = _refine(c, t, h, 1)
        if r == R_DISCARD:
            return _error(c, K_EXHAUSTED, first, -1, 2, c.err_t, c.err_h)
    return r


cdef inline void _record(const double* vals, Py_ssize_t nrec, const Py_ssize_t* rec_slot,
                         const Py_ssize_t* rec_off, const int* rec_kind, char* row) noexcept nogil:
    cdef Py_ssize_t j
    cdef double v
    for j in range(nrec):
        v = vals[rec_slot[j]]
        if rec_kind[j] == 0:
            (<double*>(row + rec_off[j]))[0] = v
        elif rec_kind[j] == 1:
            (<int32_t*>(row + rec_off[j]))[0] = <int32_t>v
        else:
            (<char*>(row + rec_off[j]))[0] = v != 0


cdef void _fill(Batch* out, const size_t[::1] fn, const int[::1] real,
                const unsigned int[::1] vr, const Py_ssize_t[::1] vr_lo,
                const Py_ssize_t[::1] slots) noexcept:
    cdef Py_ssize_t b
    cdef size_t j
    for b in range(fn.shape[0]):
        out[b].fn = <void*>fn[b]
        out[b].real = real[b]
        out[b].vr = &vr[vr_lo[b]] if vr.shape[0] else NULL
        out[b].n = vr_lo[b + 1] - vr_lo[b]
        out[b].slots = &slots[vr_lo[b]] if slots.shape[0] else NULL
        out[b].contiguous = out[b].n > 0
        for j in range(1, out[b].n):
            if out[b].slots[j] != out[b].slots[0] + <Py_ssize_t>j:
                out[b].contiguous = 0


def run(const size_t[::1] comp, const size_t[::1] do_step,
        const size_t[::1] get_state, const size_t[::1] set_state,
        const size_t[::1] states,
        const size_t[::1] set_fn, const int[::1] set_real, const unsigned int[::1] set_vr,
        const Py_ssize_t[::1] set_vr_lo, const Py_ssize_t[::1] set_slots,
        const Py_ssize_t[::1] set_lo, const Py_ssize_t[::1] set_hi,
        const size_t[::1] get_fn, const int[::1] get_real, const unsigned int[::1] get_vr,
        const Py_ssize_t[::1] get_vr_lo, const Py_ssize_t[::1] get_slots,
        const Py_ssize_t[::1] get_lo, const Py_ssize_t[::1] get_hi,
        double[::1] vals, const double[::1] times, double h,
        const double[:, ::1] ext, const Py_ssize_t[::1] ext_slots,
        size_t result, Py_ssize_t row_stride, Py_ssize_t rec_every,
        const Py_ssize_t[::1] rec_slot, const Py_ssize_t[::1] rec_off, const int[::1] rec_kind,
        bint jacobi, bint rollback, int max_retries,
        object tick, Py_ssize_t tick_every,
        bint realtime, double spin, double[::1] lateness, double[:, ::1] do_step_time):
    """Run the macro steps 0..n-1 (n = len(times) - 1) and write rows 0..n/rec_every of the
    result: row j after step j*rec_every - 1 (rec_every divides n).

    Batch b of the sets moves set_vr[set_vr_lo[b]:set_vr_lo[b+1]] with the slots at the
    same positions of set_slots; instance i's set batches are set_lo[i]:set_hi[i] (gets
    alike). states[i]: address of instance i's array of max_retries + 1 saved-state
    pointers. tick(k) is called with the GIL every tick_every steps (0: never). realtime:
    step k starts no earlier than loop start + k*h, lateness[k] receives how late it
    started, the last ``spin`` seconds of each wait busy-waited; do_step_time (m, n) receives each doStep's wall time (shape (0, 0): not
    measured).

    Returns (error, loop_time, retries, substeps); error None or (kind, instance, batch,
    status, t, h) with kind "set", "get", "fmi2DoStep", "fmi2GetFMUstate",
    "fmi2SetFMUstate" or "exhausted".
    """
    cdef Ctx c
    cdef Py_ssize_t n = times.shape[0] - 1
    cdef Py_ssize_t nb_set = set_fn.shape[0], nb_get = get_fn.shape[0]
    cdef Py_ssize_t nrec = rec_slot.shape[0], next_ = ext_slots.shape[0]
    cdef Py_ssize_t k, e, b, widest = 1
    cdef int r = R_OK, i
    cdef double start = 0.0, deadline, now, loop_time
    cdef long old_slack = -1
    cdef char* res = <char*>result

    c.m = comp.shape[0]
    c.nslots = vals.shape[0]
    c.vals = &vals[0]
    c.jacobi = jacobi
    c.rollback = rollback
    c.max_retries = max_retries
    c.no_prior = 0 if rollback else 1
    c.retries = 0
    c.substeps = 0
    c.n = n
    c.k = 0
    c.timing = do_step_time.shape[0] == c.m and do_step_time.shape[1] == n and c.m > 0
    c.do_step_time = &do_step_time[0, 0] if c.timing else NULL
    c.comp = <void**>&comp[0]
    c.do_step = <do_step_fn*>&do_step[0]
    c.get_state = <get_state_fn*>&get_state[0]
    c.set_state = <set_state_fn*>&set_state[0]
    c.states = <void***>&states[0]
    c.set_lo, c.set_hi = &set_lo[0], &set_hi[0]
    c.get_lo, c.get_hi = &get_lo[0], &get_hi[0]
    for b in range(nb_set):
        widest = max(widest, set_vr_lo[b + 1] - set_vr_lo[b])
    for b in range(nb_get):
        widest = max(widest, get_vr_lo[b + 1] - get_vr_lo[b])
    c.sets = <Batch*>calloc(nb_set + 1, sizeof(Batch))
    c.gets = <Batch*>calloc(nb_get + 1, sizeof(Batch))
    c.dbuf = <double*>calloc(widest, sizeof(double))
    c.ibuf = <int*>calloc(widest, sizeof(int))
    c.saved = <double*>calloc((max_retries + 1) * c.nslots + 1, sizeof(double))
    try:
        if not (c.sets and c.gets and c.dbuf and c.ibuf and c.saved):
            raise MemoryError()
        _fill(c.sets, set_fn, set_real, set_vr, set_vr_lo, set_slots)
        _fill(c.gets, get_fn, get_real, get_vr, get_vr_lo, get_slots)
        _record(c.vals, nrec, &rec_slot[0] if nrec else NULL, &rec_off[0] if nrec else NULL,
                &rec_kind[0] if nrec else NULL, res)
        if realtime:
            old_slack = aspi_set_timer_slack(1000)  # 1 us instead of Linux's 50 us
        with nogil:
            start = aspi_now()
            k = 0
            while k < n:
                if realtime:
                    deadline = start + k * h
                    now = aspi_now()
                    if now < deadline:
                        aspi_wait_until(deadline, spin)
                        now = aspi_now()
                    lateness[k] = now - deadline
                c.k = k
                for e in range(next_):
                    c.vals[ext_slots[e]] = ext[k, e]
                r = _macro_step(&c, times[k], h)
                if r != R_OK:
                    break
                k += 1
                if k % rec_every == 0:
                    _record(c.vals, nrec, &rec_slot[0] if nrec else NULL,
                            &rec_off[0] if nrec else NULL, &rec_kind[0] if nrec else NULL,
                            res + (k // rec_every) * row_stride)
                if tick_every > 0 and k % tick_every == 0 and k < n:
                    with gil:
                        tick(k)
            if realtime and r == R_OK:
                aspi_wait_until(start + n * h, spin)
            loop_time = aspi_now() - start
    finally:
        if realtime:
            aspi_set_timer_slack(old_slack)
        free(c.sets)
        free(c.gets)
        free(c.dbuf)
        free(c.ibuf)
        free(c.saved)
    error = None
    if r != R_OK:
        error = (_KINDS[c.err_kind], c.err_inst, c.err_batch, c.err_status, c.err_t, c.err_h)
    return error, loop_time, c.retries, c.substeps
