"""Four items at a time: the Householder tridiagonalisation of four symmetric matrices at once, one
matrix per lane of LLVM's ``<4 x double>`` (AVX's ymm registers where the machine has them; two SSE
halves or NEON pairs where not: LLVM legalises the type on every target).

numba vectorises a loop only through LLVM's loop vectoriser (its SLP vectoriser is off: it had
miscompiled, numba PR 8852), which does not see across the items of a batch; the frequencies' dense
reduction (:func:`model.kernels.modal._householder`, about (4/3) n³ flops per item) is already at the
scalar arithmetic rate.  The operations here are numba intrinsics that emit the vector loads, stores
and arithmetic themselves, so that each instruction serves four items.

Layout ("lanes last"): a matrix batch is a flat float64 array, entry (i, j) of lane l at
``(i n + j) · 4 + l`` (only the lower triangle is read and written); a vector batch (d, e, v, w) at
``i · 4 + l``; a per-lane scalar batch (τ, scale) at ``l``.  Each lane performs the arithmetic of
LAPACK's dsytd2 (lower) on its own matrix, in the order of :func:`model.kernels.modal._householder`
(whose A v, four rows at a time, keeps the row-by-row order of its terms), without fused
multiply-adds: each lane's tridiagonal equals that function's bit for bit (the tests check it; a
zero coupling may differ in its sign: a column already reduced takes the identity reflector's null
update, which that function skips, and which can turn −0.0 below it into +0.0; only |e| and e²
are used), and a lane's NaN or infinity stays in its lane.
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from ._jit import jit

__all__ = ["LANES4", "householder4"]

#: items per vector
LANES4 = 4

_V4 = ir.VectorType(ir.DoubleType(), LANES4)


def _flat_f8(*tys) -> bool:
    """Whether every type is a one-dimensional C-contiguous float64 array (else the intrinsic does
    not type: numba reports the call as unsupported)."""
    return all(isinstance(t, types.Array) and t.ndim == 1 and t.layout == "C" and t.dtype == types.float64
               for t in tys)


def _ints(*tys) -> bool:
    return all(isinstance(t, types.Integer) for t in tys)


def _data(context, builder, sig, args, i):
    """The data pointer (double*) of array argument i."""
    return context.make_array(sig.args[i])(context, builder, args[i]).data


def _idx(builder, value):
    """An integer argument as intp."""
    return builder.sext(value, cgutils.intp_t) if value.type.width < cgutils.intp_t.width else value


def _ptr(builder, data, offset):
    return builder.bitcast(builder.gep(data, [offset]), _V4.as_pointer())


def _load(builder, data, offset):
    return builder.load(_ptr(builder, data, offset), align=8)


def _store(builder, value, data, offset):
    builder.store(value, _ptr(builder, data, offset), align=8)


def _splat(x: float):
    return ir.Constant(_V4, [ir.Constant(ir.DoubleType(), x)] * LANES4)


def _step(builder, index, base):
    """base + 4 · index (the lanes-last offset of the index-th row after base)."""
    return builder.add(base, builder.mul(index, ir.Constant(cgutils.intp_t, LANES4)))


@intrinsic
def _reflectors(typingctx, a, n, k, d, e, v, tau, scale):
    """Column k of each lane's matrix (n, n): ``x = Σ_{i ≥ k+2} a_ik²``, α = a_{k+1,k},
    ``β = −sign(α) √(α² + x)``, ``τ = (β − α)/β``, the reflector's scale 1/(α − β) (where x = 0:
    τ = 0, scale 0, β = α, the identity); d[k] = a_kk, e[k+1] = β, v[k+1] = 1,
    ``v[i] = a_ik · scale`` (i ≥ k + 2); tau, scale (4,) the lanes' τ and scale."""
    if not (_flat_f8(a, d, e, v, tau, scale) and _ints(n, k)):
        return None
    sig = types.void(a, n, k, d, e, v, tau, scale)

    def codegen(context, builder, signature, args):
        ad, dd, ed, vd, td, sd = (_data(context, builder, signature, args, i) for i in (0, 3, 4, 5, 6, 7))
        nn, kk = _idx(builder, args[1]), _idx(builder, args[2])
        one, two = ir.Constant(cgutils.intp_t, 1), ir.Constant(cgutils.intp_t, 2)
        k1, k2 = builder.add(kk, one), builder.add(kk, two)
        col = lambda i: _step(builder, builder.add(builder.mul(i, nn), kk), ir.Constant(cgutils.intp_t, 0))  # noqa: E731
        count = builder.sub(nn, k2)
        xn = cgutils.alloca_once_value(builder, _splat(0.0))
        with cgutils.for_range(builder, count) as loop:
            x = _load(builder, ad, col(builder.add(k2, loop.index)))
            builder.store(builder.fadd(builder.load(xn), builder.fmul(x, x)), xn)
        x2 = builder.load(xn)
        alpha = _load(builder, ad, col(k1))
        zero_off = ir.Constant(cgutils.intp_t, 0)
        _store(builder, _load(builder, ad, col(kk)), dd, _step(builder, kk, zero_off))
        sqrt = cgutils.get_or_insert_function(builder.module, ir.FunctionType(_V4, [_V4]), "llvm.sqrt.v4f64")
        r = builder.call(sqrt, [builder.fadd(builder.fmul(alpha, alpha), x2)])
        beta = builder.select(builder.fcmp_ordered(">=", alpha, _splat(0.0)), builder.fsub(_splat(0.0), r), r)
        t = builder.fdiv(builder.fsub(beta, alpha), beta)
        s = builder.fdiv(_splat(1.0), builder.fsub(alpha, beta))
        none = builder.fcmp_ordered("==", x2, _splat(0.0))
        t = builder.select(none, _splat(0.0), t)
        s = builder.select(none, _splat(0.0), s)
        beta = builder.select(none, alpha, beta)
        _store(builder, t, td, zero_off)
        _store(builder, s, sd, zero_off)
        _store(builder, beta, ed, _step(builder, k1, zero_off))
        _store(builder, _splat(1.0), vd, _step(builder, k1, zero_off))
        with cgutils.for_range(builder, count) as loop:
            i = builder.add(k2, loop.index)
            _store(builder, builder.fmul(_load(builder, ad, col(i)), s), vd, _step(builder, i, zero_off))
        return context.get_dummy_value()

    return sig, codegen


def _row_signature(a, v, w, row, vrow, first, count):
    """The signature of a row operation on arrays a, v, w at offsets row, vrow, first over count
    entries, or None (not typed) unless those are float64 arrays and integers."""
    if not (_flat_f8(a, v, w) and _ints(row, vrow, first, count)):
        return None
    return types.void(a, v, w, row, vrow, first, count)


def _row_args(context, builder, signature, args):
    """A row operation's arguments: the three data pointers and the four offsets as intp."""
    return (*(_data(context, builder, signature, args, i) for i in range(3)), *(_idx(builder, x) for x in args[3:]))


@intrinsic
def _row_product(typingctx, a, v, w, row, vrow, first, count):
    """Row i's part of ``p = A22 v`` from the lower triangle (4 wide): with the row's entries from
    column `first` at offset `row` (a[row + 4t], t < count, then the diagonal a[row + 4 count]) and
    v[i] at offset `vrow`: ``w[i] += a_ii v_i + Σ_t a_it v_t`` and ``w[t] += a_it v_i``
    (v[t], w[t] at offset first + 4t)."""
    sig = _row_signature(a, v, w, row, vrow, first, count)
    if sig is None:
        return None

    def codegen(context, builder, signature, args):
        ad, vd, wd, row_, vrow_, first_, cnt = _row_args(context, builder, signature, args)
        vi = _load(builder, vd, vrow_)
        acc = cgutils.alloca_once_value(builder, builder.fmul(_load(builder, ad, _step(builder, cnt, row_)), vi))
        with cgutils.for_range(builder, cnt) as loop:
            oa, oj = _step(builder, loop.index, row_), _step(builder, loop.index, first_)
            x = _load(builder, ad, oa)
            builder.store(builder.fadd(builder.load(acc), builder.fmul(x, _load(builder, vd, oj))), acc)
            _store(builder, builder.fadd(_load(builder, wd, oj), builder.fmul(x, vi)), wd, oj)
        _store(builder, builder.fadd(_load(builder, wd, vrow_), builder.load(acc)), wd, vrow_)
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _symmetric_w(typingctx, v, w, first, count, tau):
    """``w = τ p − (τ/2)(τ pᵀv) v`` over the `count` rows from offset `first` (p in w on entry)."""
    if not (_flat_f8(v, w, tau) and _ints(first, count)):
        return None
    sig = types.void(v, w, first, count, tau)

    def codegen(context, builder, signature, args):
        vd, wd, td = (_data(context, builder, signature, args, i) for i in (0, 1, 4))
        first_, cnt = _idx(builder, args[2]), _idx(builder, args[3])
        t = _load(builder, td, ir.Constant(cgutils.intp_t, 0))
        pv = cgutils.alloca_once_value(builder, _splat(0.0))
        with cgutils.for_range(builder, cnt) as loop:
            o = _step(builder, loop.index, first_)
            x = builder.fmul(_load(builder, wd, o), t)
            _store(builder, x, wd, o)
            builder.store(builder.fadd(builder.load(pv), builder.fmul(x, _load(builder, vd, o))), pv)
        half = builder.fmul(builder.fmul(_splat(0.5), t), builder.load(pv))
        with cgutils.for_range(builder, cnt) as loop:
            o = _step(builder, loop.index, first_)
            _store(builder, builder.fsub(_load(builder, wd, o), builder.fmul(half, _load(builder, vd, o))), wd, o)
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _rank_two_row(typingctx, a, v, w, row, vrow, first, count):
    """Row i of ``A22 −= v wᵀ + w vᵀ`` (lower triangle, 4 wide): a[row + 4t] −= v_i w_t + w_i v_t for
    t < count, v_i, w_i at offset `vrow`, v_t, w_t at first + 4t."""
    sig = _row_signature(a, v, w, row, vrow, first, count)
    if sig is None:
        return None

    def codegen(context, builder, signature, args):
        ad, vd, wd, row_, vrow_, first_, cnt = _row_args(context, builder, signature, args)
        vi, wi = _load(builder, vd, vrow_), _load(builder, wd, vrow_)
        with cgutils.for_range(builder, cnt) as loop:
            oa, oj = _step(builder, loop.index, row_), _step(builder, loop.index, first_)
            t = builder.fadd(builder.fmul(vi, _load(builder, wd, oj)), builder.fmul(wi, _load(builder, vd, oj)))
            _store(builder, builder.fsub(_load(builder, ad, oa), t), ad, oa)
        return context.get_dummy_value()

    return sig, codegen


@jit(error_model="numpy")
def householder4(a, n, d, e, v, w, tau, scale):
    """The tridiagonals of four symmetric matrices (n, n) at once: a (n n 4,) lanes last (module
    doc; their lower triangles, destroyed); diagonals into d (n 4,), subdiagonals into e (n 4,)
    (e[i] couples i − 1 and i; e[0] = 0); v, w (n 4,), tau, scale (4,) scratch.  Column k:
    the reflectors (:func:`_reflectors`), ``p = A22 v`` row by row, ``w = τ p − (τ/2)(τ pᵀv) v``,
    ``A22 −= v wᵀ + w vᵀ`` (LAPACK's dsytd2, as :func:`model.kernels.modal._householder`)."""
    q = 4  # = LANES4
    for k in range(n - 2):
        _reflectors(a, n, k, d, e, v, tau, scale)
        for i in range((k + 1) * q, n * q):
            w[i] = 0.0
        for i in range(k + 1, n):
            _row_product(a, v, w, (i * n + k + 1) * q, i * q, (k + 1) * q, i - k - 1)
        _symmetric_w(v, w, (k + 1) * q, n - k - 1, tau)
        for i in range(k + 1, n):
            _rank_two_row(a, v, w, (i * n + k + 1) * q, i * q, (k + 1) * q, i - k)
    for lane in range(q):
        if n >= 2:
            d[(n - 2) * q + lane] = a[((n - 2) * n + n - 2) * q + lane]
            e[(n - 1) * q + lane] = a[((n - 1) * n + n - 2) * q + lane]
        d[(n - 1) * q + lane] = a[((n - 1) * n + n - 1) * q + lane]
        e[lane] = 0.0
