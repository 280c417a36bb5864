"""The one engine for a linear recursion ``x[k+1] = A x[k] + B u[k]``: first-order IIR filters.

A constant-coefficient recursion over a long record would cost one Python-level
matrix product per step. :class:`LinearRecursion` runs it instead in compiled code
(:func:`scipy.signal.lfilter`), after a change of coordinates that decouples (or
triangularises) ``A``:

``"modal"``
    ``A = V Λ V⁻¹``: with ``w = V⁻¹ x`` every eigenvalue is one first-order filter
    ``w_i[k+1] = λ_i w_i[k] + (V⁻¹ B u[k])_i``. Real arithmetic for a real
    eigenvalue; one complex filter for each complex-conjugate pair (the input is
    real, so the other member of the pair is its conjugate and ``x = Re(Σ 2 V_i w_i)``).
``"schur"``
    The complex Schur form ``A = U T Uᴴ`` (U unitary, so always well conditioned):
    a triangular cascade, the last component a first-order filter of its input and
    each solved component feeding the ones above it through ``T``.
``"dense"``
    No change of coordinates: the record in blocks of ``b`` steps, each block's
    outputs one row of a matrix product of its inputs and its start state, and only
    the state at each block's end carried (densely, one ``n × n`` product per block;
    see *How the dense form runs*). For a large ``A`` whose modal form is ill
    conditioned, where the Schur form's ``n²`` filters are slow.
``"loop"``
    The recursion as written, one matrix product per step in Python: the reference
    the others are checked against.

An output matrix ``C`` (optional) makes :meth:`LinearRecursion.run` give ``C x[k]``
instead of the states; the dense form then never forms the states.

How the modal form runs
-----------------------
With no more inputs than states (``m <= n``: the Kalman filter's and smoother's
constant-gain recursions) the record is cut into blocks of ``b`` steps (4 to 32 for
the models of hcobs, a rule of the input and state counts: :data:`_BLOCK_BUDGET`).
Within a block the states are the loop's own sum of Markov parameters,
``x[s+i+1] = Σ_{j<=i} A^{i-j} B u[s+j] + A^{i+1} x[s]`` (the powers ``A^k``,
``k <= b``, by repeated products), so a block is one row of a matrix product
``[u[s..s+b-1], z[s]] @ [G; H]`` of ``b m + n_modes`` columns. Only
the state ``z`` at each block's end is carried from block to block, in modal
coordinates: one first-order filter per mode with the pole ``λ^b``, over ``L / b``
samples. The rounding is that of the loop within a block and that of the modal form
(amplified by at most ``cond(V)``) across blocks, and no power above ``A^b`` nor
below ``λ^b`` is formed, so nothing grows with the record. It does ``b m n``
multiply-adds per step in single-threaded BLAS calls (grouped in one NumPy call)
where the mode-by-mode run does ``m + n`` per mode and a compiled filter step (a
complex filter costs five times a real one) per mode, around transposes of the
whole record: on the 12-state half-car model 0.35 (filter, 4 inputs) and 0.55
(smoother, 12 inputs) of its time for 156 001 steps. With more inputs than states (the
first-order-hold simulation's lifted inputs) each mode is filtered over the whole
record instead (:func:`scipy.signal.lfilter`).

How the dense form runs
-----------------------
With ``x[s]`` the state before block ``s`` (``b`` steps), the block's outputs are
``C x[s+i+1] = C A^{i+1} x[s] + Σ_{j<=i} C A^{i-j} B u[s+j]``, ``i < b``: for all
blocks at once ``[u[s..s+b-1]] @ G + [x[s]] @ H``, ``G`` the block-Toeplitz matrix of
the Markov parameters ``C A^k B`` and ``H`` the rows ``C A^{i+1}``. The state at the
block's end, ``x[s+b] = A^b x[s] + Σ_j A^{b-1-j} B u[s+j]``, is its driven part (one
product over all blocks) plus ``A^b`` times the carried state: a Python loop of one
``n × n`` product per block, the only sequential part. The powers ``A^k``, ``k <= b``,
come by doubling (the next ``2^j`` from the first ``2^j``, one product with
``A^(2^j)``, which then squares), so the rounding is that of products of ``A`` within a
block and of ``L / b`` dense products across blocks, with no amplification by a basis
change. Per step it costs ``b m q + n q + m n + n² / b`` multiply-adds
(``q`` outputs), in BLAS products; ``b`` is the power of two nearest their optimum
``n / sqrt(m q)``, 2 to :data:`DENSE_MAX_BLOCK_STEPS`. On the 325-state road model of
:mod:`hcobs.pipeline.road_noise` (the Kalman predictor's innovations: 4 inputs and
outputs, 30 000 samples, ``b = 64``) a run takes 0.03 s and the eigendecomposition of
the conditioning rule 0.1 s, where the Schur form's run took 14 s (one core, loaded).

The conditioning rule
---------------------
``method="auto"`` takes the modal form when every eigenvalue is finite and the
eigenvector matrix has a 2-norm condition number ``cond(V) <= MAX_MODAL_CONDITION``
(1e6); otherwise the Schur form up to :data:`DENSE_MIN_STATES` states and the dense
form above. A matrix far above the threshold is told by one LU of ``V`` (a lower bound
of its condition number, :func:`_condition_surely_above`), without the SVD.
Rounding in the modal coordinates is amplified by at most ``cond(V)``, so the modal
states are within about ``1e6 · eps ≈ 2e-10`` of the loop's relative to their size;
the Schur and dense forms have no such amplification, but the Schur form costs ``n²``
instead of ``n`` filter updates. (The vehicle models of hcobs are far from the
threshold: ``cond(V)`` is ~70 for the half-car's first-order-hold transition and ~200
to 2 000 for the Kalman filter's and smoother's constant-gain recursions; the ALS road
models' predictors, with their delay lines, are at 1e17-1e19.)

Used by the constant-gain Kalman filter and RTS smoother
(:mod:`hcobs.estimation.kalman`), the first-order-hold simulation
(:mod:`hcobs.lti.foh`) and the ALS's predictor innovations
(:func:`hcobs.estimation.als.predictor_innovations`).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.signal

from hcobs._validation import InputError, as_finite_array, check_choice

__all__ = [
    "DENSE_MAX_BLOCK_STEPS",
    "DENSE_MIN_STATES",
    "MAX_MODAL_CONDITION",
    "RECURSION_METHODS",
    "LinearRecursion",
    "rows_times",
]

#: The conditioning rule: modal coordinates when ``cond(V) <= MAX_MODAL_CONDITION``.
MAX_MODAL_CONDITION = 1e6

#: Above this many states an ill-conditioned ``A`` runs in the dense form, up to it in
#: the Schur form, whose ``n²`` first-order filters over the record grow with ``n²``
#: (14 s at 325 states and 30 000 samples, the ALS's road predictor; the dense form
#: 0.03 s), while below it the Schur form's filters cost little.
DENSE_MIN_STATES = 32

#: Longest block of the dense form (steps): its Toeplitz matrix is ``b m × b q``, which
#: this bounds (512 × 512 for 4 inputs and outputs) where the cost rule would ask more.
DENSE_MAX_BLOCK_STEPS = 128

#: Accepted ``method`` values of :class:`LinearRecursion`.
RECURSION_METHODS = ("auto", "modal", "schur", "dense", "loop")


#: Row blocks of a time-first product hold at most this many multiply-adds: below
#: OpenBLAS's threshold for threading a GEMM (65 536 x 4), so a long product runs
#: single-threaded in cache-sized blocks (on a loaded 2-core machine a threaded
#: (720 000, 12) @ (12, 12) product took 0.40 s, the blocks 0.07 s; quiet, 2x faster).
_BLOCK_MULTIPLY_ADDS = 262_144


def rows_times(rows: np.ndarray, matrix: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``rows @ matrix`` for a long time-first ``rows`` (L, k), computed in row blocks.

    ``out`` (shape ``(L, matrix.shape[1])``) receives the product if given; it may be
    ``rows`` itself for a square ``matrix`` (each block is copied before it is
    overwritten). Any stride of ``rows`` works (a reversed view too: each block is
    copied contiguous, where NumPy's matmul would fall back to its slow non-BLAS loop).

    Examples
    --------
    >>> x = np.arange(6.0).reshape(3, 2)
    >>> rows_times(x, np.array([[0.0, 1.0], [1.0, 0.0]])).tolist()
    [[1.0, 0.0], [3.0, 2.0], [5.0, 4.0]]
    """
    k, m = matrix.shape
    if out is None:
        out = np.empty((rows.shape[0], m), dtype=np.result_type(rows, matrix))
    step = max(64, _BLOCK_MULTIPLY_ADDS // max(k * m, 1))
    copy = not rows.flags.c_contiguous or np.shares_memory(rows, out)
    for start in range(0, rows.shape[0], step):
        block = rows[start : start + step]
        np.matmul(np.array(block) if copy else block, matrix, out=out[start : start + step])
    return out


def _columns_times(rows: np.ndarray, matrix: np.ndarray) -> np.ndarray:
    """``(rows @ matrix).T``, C-contiguous (one row per column of ``matrix``), computed in
    the row blocks of :func:`rows_times` (a single product of this size is threaded)."""
    k, m = matrix.shape
    out = np.empty((m, rows.shape[0]))
    step = max(64, _BLOCK_MULTIPLY_ADDS // max(k * m, 1))
    for start in range(0, rows.shape[0], step):
        block = np.ascontiguousarray(rows[start : start + step])
        out[:, start : start + step] = np.matmul(matrix.T, block.T)
    return out


#: The blocked modal run's block length ``b`` (module docstring) balances the block's
#: product, ``b m n`` multiply-adds per step, against the carried filters, ``1 / b``
#: of a filter step per mode: ``b`` is the power of two nearest ``sqrt(_BLOCK_BUDGET /
#: (m n))``. Measured on the half-car (12 states; the fastest of b = 4, 6, 8, 12, 16):
#: its filter (4 inputs) at b = 8-12 (rule: 8), its smoother (12 inputs) at b = 4-6
#: (rule: 4); the Golden Car's forced run (1 input, 4 states) takes 32 by the rule.
_BLOCK_BUDGET = 4096


def _block_steps(n_inputs: int, n_states: int) -> int:
    """The block length of the blocked modal run (:data:`_BLOCK_BUDGET`), 2 to 64."""
    b = 2.0 ** round(0.5 * np.log2(_BLOCK_BUDGET / (n_inputs * n_states)))
    return int(min(64, max(2, b)))


#: Blocks of a blocked run copied (with their carried states) into one buffer of
#: the product's rows at a time.
_CHUNK_BLOCKS = 2048


def _grouped_times(rows: np.ndarray, matrix: np.ndarray, out: np.ndarray) -> None:
    """``out[...] = rows @ matrix`` for C-contiguous ``rows`` and ``out``, as one NumPy
    call over groups of rows small enough for a single-threaded GEMM each (the size
    rule of :func:`rows_times`, without its Python loop)."""
    k, m = matrix.shape
    group = max(8, _BLOCK_MULTIPLY_ADDS // max(k * m, 1))
    whole = rows.shape[0] - rows.shape[0] % group
    if whole:
        np.matmul(rows[:whole].reshape(-1, group, k), matrix, out=out[:whole].reshape(-1, group, m))
    if whole < rows.shape[0]:
        np.matmul(rows[whole:], matrix, out=out[whole:])


class _ModalBlocks:
    """The matrices of the blocked modal run of ``x[k+1] = A x[k] + B u[k]`` (module
    docstring), for blocks of ``b`` steps, both directions of time.

    Row-vector convention (time-first records): a block's inputs ``u[s..s+b-1]``
    flattened to ``b m`` (step-major) and its states to ``b n``. ``z`` is the modal
    state, real (a complex mode as its (re, im) pair): ``x = z @ modes_out``,
    ``z = x @ state_in``, and ``z @ P_k`` advances it ``k`` steps.
    """

    def __init__(self, A, B, state_in, modes_out, poles: np.ndarray, n_complex: int, b: int):
        n, m = B.shape
        self.b, self.state_in = b, state_in
        self.n_complex, self.poles_b = n_complex, poles**b
        powers = [np.eye(n)]
        for _ in range(b):
            powers.append(A @ powers[-1])
        markov = np.stack([(power @ B).T for power in powers[:b]])  # (b, m, n): (A^k B)ᵀ
        lag = np.arange(b)[None, :] - np.arange(b)[:, None]  # [j, i] = i - j
        # forward: output i takes input j <= i; backward: output i takes input j >= i
        forward = np.where((lag >= 0)[:, :, None, None], markov[np.maximum(lag, 0)], 0.0)
        backward = np.where((lag <= 0)[:, :, None, None], markov[np.maximum(-lag, 0)], 0.0)
        modal = [self._modal_power(poles, n_complex, k) for k in range(b + 1)]
        input_in = B.T @ state_in
        ahead = np.stack([modal[i + 1] @ modes_out for i in range(b)], axis=1)  # z(s) -> x(s+i+1)
        behind = np.stack([modal[b - i] @ modes_out for i in range(b)], axis=1)
        ncol = state_in.shape[1]
        self.products = {
            False: np.vstack(
                [forward.transpose(0, 2, 1, 3).reshape(b * m, b * n), ahead.reshape(ncol, b * n)]
            ),
            True: np.vstack(
                [backward.transpose(0, 2, 1, 3).reshape(b * m, b * n), behind.reshape(ncol, b * n)]
            ),
        }
        # the block's inputs -> the modal state at its end (forward) or start (backward)
        self.carried = {
            False: np.vstack([input_in @ modal[b - 1 - j] for j in range(b)]),
            True: np.vstack([input_in @ modal[j] for j in range(b)]),
        }

    @staticmethod
    def _modal_power(poles: np.ndarray, n_complex: int, k: int) -> np.ndarray:
        """``P_k``: ``z @ P_k`` multiplies each mode by ``pole**k`` (a complex mode as its
        (re, im) pair: ``(re, im) @ [[μr, μi], [-μi, μr]]``)."""
        mu = poles**k
        ncol = 2 * n_complex + poles.size - n_complex
        P = np.zeros((ncol, ncol))
        c = np.arange(n_complex)
        P[2 * c, 2 * c] = P[2 * c + 1, 2 * c + 1] = mu[:n_complex].real
        P[2 * c, 2 * c + 1] = mu[:n_complex].imag
        P[2 * c + 1, 2 * c] = -mu[:n_complex].imag
        r = np.arange(2 * n_complex, ncol)
        P[r, r] = mu[n_complex:].real
        return P

    def carry(self, blocks: np.ndarray, start: np.ndarray, reverse: bool) -> np.ndarray:
        """The modal states at the blocks' boundaries, ``(n_blocks + 1, n_modes)``: row
        ``i`` is the state before block ``i`` runs forward (row 0 is ``start``, the last
        row the state after the last block); backwards row ``i`` is the state block
        ``i`` ends in (its first step's), the last row ``start``.

        Each mode's column is filtered where it lies (strided: a transposed copy of the
        record's blocks cost more than the filters), a complex mode as its (re, im)
        columns viewed as one complex column.
        """
        nc = self.n_complex
        bounds = np.empty((blocks.shape[0] + 1, self.carried[reverse].shape[1]))
        forcing, first = (bounds[:-1], bounds[-1]) if reverse else (bounds[1:], bounds[0])
        _grouped_times(blocks, self.carried[reverse], forcing)
        first[...] = start
        order = slice(None, None, -1) if reverse else slice(None)
        complex_modes = forcing[:, : 2 * nc].view(complex)
        complex_start = first[: 2 * nc].view(complex)
        for i, pole in enumerate(self.poles_b[:nc]):
            column = complex_modes[order, i]
            filtered, _ = _first_order_block(pole, column, pole * complex_start[i : i + 1])
            column[...] = filtered
        for j, pole in enumerate(self.poles_b[nc:].real, start=2 * nc):
            column = forcing[order, j]
            filtered, _ = _first_order_block(pole, column, pole * first[j : j + 1])
            column[...] = filtered
        return bounds

    def fill(self, blocks: np.ndarray, into: np.ndarray, states: np.ndarray, reverse: bool) -> None:
        """``states`` (``(n_blocks, b n)``, C-contiguous) of the ``blocks`` (``(n_blocks,
        b m)``) from the modal states carried into them, in chunks of one buffer (which
        also lets ``states`` share memory with ``blocks``)."""
        product = self.products[reverse]
        width = blocks.shape[1]
        rows = np.empty((min(_CHUNK_BLOCKS, blocks.shape[0]), product.shape[0]))
        for start in range(0, blocks.shape[0], _CHUNK_BLOCKS):
            stop = min(start + _CHUNK_BLOCKS, blocks.shape[0])
            chunk = rows[: stop - start]
            chunk[:, :width], chunk[:, width:] = blocks[start:stop], into[start:stop]
            _grouped_times(chunk, product, states[start:stop])

    def partial(self, inputs: np.ndarray, carried: np.ndarray, reverse: bool) -> np.ndarray:
        """The ``r < b`` states of a last block (first backwards) of ``r`` steps, ``(r, n)``:
        the leading (trailing backwards) part of a block's product."""
        r, m = inputs.shape
        b, product = self.b, self.products[reverse]
        n = product.shape[1] // b
        skip = b - r if reverse else 0
        used = np.r_[skip * m : (skip + r) * m, b * m : product.shape[0]]
        rows = np.concatenate([inputs.ravel(), carried])
        return (rows @ product[used, skip * n : (skip + r) * n]).reshape(r, n)


def _dense_block_steps(n_inputs: int, n_states: int, n_outputs: int) -> int:
    """The dense form's block length: the power of two nearest ``n / sqrt(m q)``, the
    minimum of its cost per step ``b m q + n² / b`` (module docstring), 2 to
    :data:`DENSE_MAX_BLOCK_STEPS`."""
    b = 2.0 ** round(np.log2(n_states / np.sqrt(n_inputs * n_outputs)))
    return int(min(DENSE_MAX_BLOCK_STEPS, max(2, b)))


class _DenseBlocks:
    """The matrices of the dense form (module docstring) of ``x[k+1] = A x[k] + B u[k]``
    with outputs ``C x[k]``, for blocks of ``b`` steps, forward in time.

    Row-vector convention (time-first records): a block's inputs ``u[s..s+b-1]``
    flattened to ``b m`` (step-major), its outputs to ``b q``.
    """

    def __init__(self, A: np.ndarray, B: np.ndarray, C: np.ndarray, b: int):
        (n, m), q = B.shape, C.shape[0]
        self.b, self.n_outputs = b, q
        # C A^k stacked (rows k q..), A^k B side by side (columns k m..), k < b, by
        # doubling: from the powers k < 2^j the next 2^j are one product with A^(2^j)
        # each, and A^(2^j) squares (b a power of two: A^b comes out last)
        seen, reach, power = C, B, A
        while seen.shape[0] < b * q:
            seen = np.vstack([seen, seen @ power])
            reach = np.hstack([reach, power @ reach])
            power = power @ power
        markov = (seen @ B).reshape(b, q, m).transpose(0, 2, 1)  # (b, m, q): (C A^k B)ᵀ
        lag = np.arange(b)[None, :] - np.arange(b)[:, None]  # [j, i] = i - j
        toeplitz = np.where((lag >= 0)[:, :, None, None], markov[np.maximum(lag, 0)], 0.0)
        self.inputs_out = toeplitz.transpose(0, 2, 1, 3).reshape(b * m, b * q)  # G
        # H: C A^(i+1) for output i, (n, b q)
        ahead = np.vstack([seen[q:], C @ power])
        self.state_out = ahead.reshape(b, q, n).transpose(2, 0, 1).reshape(n, b * q)
        # the block's inputs -> the state at its end (input j by A^(b-1-j) B); A^b
        self.inputs_end = reach.reshape(n, b, m)[:, ::-1].transpose(1, 2, 0).reshape(b * m, n)
        self.power_end = power.T

    def run(self, u: np.ndarray, x0: np.ndarray) -> np.ndarray:
        """The outputs ``C x[1..L]`` (``(L, q)``) of ``u[0..L-1]`` from ``x[0] = x0``; the
        record padded with zeros to whole blocks (causal: no kept output changes)."""
        (L, m), b = u.shape, self.b
        count = -(-L // b)
        padded = np.zeros((count * b, m))
        padded[:L] = u
        blocks = padded.reshape(count, b * m)
        driven = rows_times(blocks, self.inputs_end)
        starts = np.empty((count, self.power_end.shape[0]))
        x = np.array(x0, dtype=float)
        for k in range(count):  # the one sequential part: a dense product per block
            starts[k] = x
            x = x @ self.power_end + driven[k]
        outputs = rows_times(blocks, self.inputs_out)
        outputs += rows_times(starts, self.state_out)
        return outputs.reshape(count * b, self.n_outputs)[:L]


#: Rows of :meth:`LinearRecursion.run` filtered at once in modal coordinates: each
#: block's mode inputs, one contiguous row per mode, stay in the cache (a strided
#: column per mode of the whole record cost more than its filter).
_MODAL_BLOCK_ROWS = 16384


def _condition_surely_above(V: np.ndarray, limit: float) -> bool:
    """True when one LU of ``V`` shows ``cond₂(V) > limit``, without its SVD.

    LAPACK's ``gecon`` estimates ``‖V⁻¹‖₁`` from below (the norm of ``V⁻¹ x`` for one
    unit vector ``x``), so its ``1 / rcond <= cond₁(V)``, and ``cond₂ >= cond₁ / n``. The
    road models' predictors (``cond(V)`` 1e17-1e19) are decided here; a matrix near
    the limit goes on to the SVD. An eigendecomposition's ``V`` has unit columns.
    """
    getrf, gecon = scipy.linalg.lapack.get_lapack_funcs(("getrf", "gecon"), (V,))
    lu, _, info = getrf(V)
    if info > 0:  # an exact zero pivot: singular
        return True
    rcond, _ = gecon(lu, np.linalg.norm(V, 1), norm="1")
    return bool(rcond * V.shape[0] * limit < 1.0)


def _copied(values: np.ndarray, out: np.ndarray) -> np.ndarray:
    out[...] = values
    return out


def _first_order(pole, drive: np.ndarray, start) -> np.ndarray:
    """``w[k] = pole w[k-1] + drive[k]`` for ``k = 0..L-1`` from ``w[-1] = start``."""
    out, _ = scipy.signal.lfilter([1.0], [1.0, -pole], drive, zi=[pole * start])
    return out


def _first_order_block(pole, drive: np.ndarray, state: np.ndarray):
    """``(w, final state)`` of ``w[k] = pole w[k-1] + drive[k]`` from lfilter's state
    ``pole * w[-1]``: blocks filtered one after the other join as one run would."""
    return scipy.signal.lfilter([1.0], [1.0, -pole], drive, zi=state)


class LinearRecursion:
    """``x[k+1] = A x[k] + B u[k]``, evaluated by first-order IIR filters (module docstring).

    Parameters
    ----------
    transition : array_like of shape (n, n)
        ``A`` (real).
    input_matrix : array_like of shape (n, m), optional
        ``B`` (real); default the identity (the inputs are the forcing ``B u`` itself).
    method : {"auto", "modal", "schur", "dense", "loop"}
        ``"auto"`` applies the conditioning rule; ``"modal"`` refuses a matrix that
        fails it (:class:`InputError`).
    output_matrix : array_like of shape (q, n), keyword-only, optional
        ``C`` (real): :meth:`run` gives ``C x[k]`` instead of the states (default: the
        states). The dense form computes only these outputs.

    Attributes
    ----------
    method : str
        The method used: ``"modal"``, ``"schur"``, ``"dense"`` or ``"loop"``.
    condition : float
        ``cond(V)`` of the eigenvector matrix (inf if an eigenvalue is not finite).
    eigenvalues : ndarray of shape (n,), complex
        Of ``A`` (:func:`numpy.linalg.eig`, which the conditioning rule needs anyway).
    n_states, n_inputs, n_outputs : int
        ``n``, ``m``, and ``q`` (``n`` without an output matrix).

    Examples
    --------
    A damped rotation driven by a unit step in its first state, against the loop:

    >>> A = 0.9 * np.array([[np.cos(0.3), -np.sin(0.3)], [np.sin(0.3), np.cos(0.3)]])
    >>> u = np.ones((50, 1))
    >>> modal = LinearRecursion(A, [[1.0], [0.0]])
    >>> loop = LinearRecursion(A, [[1.0], [0.0]], method="loop")
    >>> modal.method, bool(np.allclose(modal.run(u), loop.run(u), rtol=0, atol=1e-13))
    ('modal', True)
    """

    def __init__(self, transition, input_matrix=None, *, method: str = "auto", output_matrix=None):
        A = as_finite_array("transition", transition, ndim=2)
        n = A.shape[0]
        if A.shape != (n, n):
            raise InputError(f"transition must be a square matrix, got shape {A.shape}")
        if input_matrix is None:
            B = np.eye(n)
        else:
            B = as_finite_array("input_matrix", input_matrix, ndim=2)
            if B.shape[0] != n:
                raise InputError(f"input_matrix must have {n} rows, got shape {B.shape}")
        check_choice("method", method, RECURSION_METHODS)
        self._C = None
        if output_matrix is not None:
            self._C = as_finite_array("output_matrix", output_matrix, ndim=2)
            if self._C.shape[1] != n:
                raise InputError(f"output_matrix must have {n} columns, got shape {self._C.shape}")
        self.n_states, self.n_inputs = n, B.shape[1]
        self.n_outputs = n if self._C is None else self._C.shape[0]
        lam, V = np.linalg.eig(A)
        self.eigenvalues = lam
        finite = bool(np.isfinite(lam).all() and np.isfinite(V).all())
        self._V, self._condition = V, (None if finite else float("inf"))
        well_conditioned = (
            finite
            and not _condition_surely_above(V, MAX_MODAL_CONDITION)
            and self.condition <= MAX_MODAL_CONDITION
        )
        if method == "modal" and not well_conditioned:
            raise InputError(
                f"method='modal' needs eigenvectors with cond(V) <= {MAX_MODAL_CONDITION:g}, "
                f"got {self.condition:.3g}; use 'auto', 'schur', 'dense' or 'loop'"
            )
        if method == "auto":
            large = n > DENSE_MIN_STATES
            method = "modal" if well_conditioned else "dense" if large else "schur"
        self.method = method
        if method == "modal":
            self._setup_modal(A, lam, V, B)
        elif method == "dense":  # its matrices are built at the first run
            self._A, self._B = A, B
            self._dense: _DenseBlocks | None = None
        elif method == "schur":
            T, U = scipy.linalg.schur(A.astype(complex), output="complex")
            self._T, self._U = T, U
            self._UH = U.conj().T
            self._UHB = self._UH @ B
        else:
            self._A, self._B = A, B

    @property
    def condition(self) -> float:
        """``cond(V)``, 2-norm, of the eigenvector matrix (inf if an eigenvalue is not
        finite); computed on first use when a bound decided the conditioning rule."""
        if self._condition is None:
            self._condition = float(np.linalg.cond(self._V))
        return self._condition

    def _setup_modal(self, A: np.ndarray, lam: np.ndarray, V: np.ndarray, B: np.ndarray) -> None:
        # Real arithmetic throughout: with ``w = V⁻¹ x`` the input of mode i is
        # ``b @ Re(V⁻¹)_iᵀ (+ 1j b @ Im(V⁻¹)_iᵀ)`` and ``x = Re(Σ_i V_i w_i)``. The mode
        # inputs and outputs are columns of real (L, n_col) arrays, a complex mode as an
        # adjacent (re, im) pair (viewed as complex for its filter), and a real eigenvalue
        # filters real data (its eigenvector is real, so the imaginary part of its input
        # never reaches x). Complex modes come first.
        n = lam.size
        Vinv = np.linalg.inv(V)
        cplx = np.flatnonzero(lam.imag > 0)  # one of each conjugate pair (weight 2)
        real = np.flatnonzero(lam.imag == 0)
        nc, nr = cplx.size, real.size
        self._lam_c, self._lam_r = lam[cplx], lam[real].real
        state_in = np.empty((n, 2 * nc + nr))
        state_in[:, 0 : 2 * nc : 2] = Vinv[cplx].real.T
        state_in[:, 1 : 2 * nc : 2] = Vinv[cplx].imag.T
        state_in[:, 2 * nc :] = Vinv[real].real.T
        modes_out = np.empty((2 * nc + nr, n))
        modes_out[0 : 2 * nc : 2] = 2.0 * V[:, cplx].real.T  # Re(2 V w) = 2 (Vr wr − Vi wi)
        modes_out[1 : 2 * nc : 2] = -2.0 * V[:, cplx].imag.T
        modes_out[2 * nc :] = V[:, real].real.T
        self._state_in, self._modes_out = state_in, modes_out
        self._input_in = B.T @ state_in  # u -> mode inputs in one product
        # the blocked run (module docstring) when it has no more inputs than states; its
        # matrices are built at the first run long enough to use them
        self._blocked = B.shape[1] <= n
        self._block_steps = _block_steps(B.shape[1], n)
        self._A, self._B = A, B
        self._blocks: _ModalBlocks | None = None

    def run(
        self, inputs, initial_state=None, *, out: np.ndarray | None = None, reverse: bool = False
    ) -> np.ndarray:
        """States ``x[1..L]`` (shape ``(L, n)``) from ``u[0..L-1]`` (``(L, m)``) and ``x[0]``.

        ``initial_state`` defaults to zero. Inputs and states are time first. ``out``
        (shape ``(L, n)``, C-contiguous rows) receives the states if given, and holds
        the modes while they are filtered (no temporary of the record's length); it
        may be ``inputs`` itself when ``m == n``. ``reverse=True`` runs the recursion
        from the last row to the first (an anti-causal filter, e.g. a smoother):
        ``states[L-1] = A x[0] + B u[L-1]``, ``states[k] = A states[k+1] + B u[k]``,
        returned in the inputs' row order. With an output matrix ``C`` the rows are
        ``C x[k]`` instead (shape ``(L, q)``, and so ``out``).
        """
        u = np.asarray(inputs, dtype=float)
        if u.ndim != 2 or u.shape[1] != self.n_inputs:
            raise InputError(f"inputs must have shape (L, {self.n_inputs}), got {u.shape}")
        x0 = np.zeros(self.n_states) if initial_state is None else np.asarray(initial_state)
        if self.method == "dense":
            dense = self._dense_blocks()
            outputs = dense.run(u[::-1], x0)[::-1] if reverse else dense.run(u, x0)
            return outputs if out is None else _copied(outputs, out)
        if self._C is not None:  # the states, then their outputs
            return rows_times(self._run_states(u, x0, None, reverse), self._C.T, out=out)
        return self._run_states(u, x0, out, reverse)

    def _dense_blocks(self) -> _DenseBlocks:
        if self._dense is None:
            C = np.eye(self.n_states) if self._C is None else self._C
            b = _dense_block_steps(self.n_inputs, self.n_states, C.shape[0])
            self._dense = _DenseBlocks(self._A, self._B, C, b)
        return self._dense

    def _run_states(
        self, u: np.ndarray, x0: np.ndarray, out: np.ndarray | None, reverse: bool
    ) -> np.ndarray:
        """:meth:`run`'s states in the modal, Schur or loop form."""
        if self.method == "modal" and self._blocked and u.shape[0] >= self._block_steps:
            return self._run_blocked(u, x0, out, reverse)
        if self.method == "modal":
            return self._run_modal(u, x0, out, reverse)
        run = self._run_schur if self.method == "schur" else self._run_loop
        states = run(u[::-1], x0)[::-1] if reverse else run(u, x0)
        return states if out is None else _copied(states, out)

    def _run_blocked(
        self, u: np.ndarray, x0: np.ndarray, out: np.ndarray | None, reverse: bool
    ) -> np.ndarray:
        """The blocked modal run (module docstring): whole blocks from the start of the
        record, the ``L mod b`` last rows as a partial block (run first backwards)."""
        if self._blocks is None:
            self._blocks = _ModalBlocks(
                self._A,
                self._B,
                self._state_in,
                self._modes_out,
                np.concatenate([self._lam_c, self._lam_r]),
                self._lam_c.size,
                self._block_steps,
            )
        blocks, b = self._blocks, self._blocks.b
        (L, m), n = u.shape, self.n_states
        states = out if out is not None and out.flags.c_contiguous else np.empty((L, n))
        whole = L - L % b
        inputs = u[:whole].reshape(whole // b, b * m)
        z0 = x0 @ self._state_in
        block_states = states[:whole].reshape(whole // b, b * n)
        if reverse:
            if whole < L:
                states[whole:] = blocks.partial(u[whole:], z0, True)
                z0 = states[whole] @ self._state_in
            bounds = blocks.carry(inputs, z0, True)
            blocks.fill(inputs, bounds[1:], block_states, True)
        else:
            bounds = blocks.carry(inputs, z0, False)
            tail = blocks.partial(u[whole:], bounds[-1], False) if whole < L else None
            blocks.fill(inputs, bounds[:-1], block_states, False)
            if tail is not None:
                states[whole:] = tail
        if out is None:
            return states
        if states is not out:
            out[...] = states
        return out

    def _run_modal(
        self, u: np.ndarray, x0: np.ndarray, out: np.ndarray | None, reverse: bool
    ) -> np.ndarray:
        """The modal run in blocks of :data:`_MODAL_BLOCK_ROWS` rows, in the order of time.

        Each block's mode inputs are formed mode by mode (one contiguous row per mode:
        ``(n_modes, rows)``), filtered from the state the previous block's filters
        ended in (:func:`scipy.signal.lfilter`'s final state, so the blocks join as one
        filter run would) and mapped back to the states of the block's rows of ``out``.
        """
        L = u.shape[0]
        out = np.empty((L, self.n_states)) if out is None else out
        nc = self._lam_c.size
        poles = [*self._lam_c, *self._lam_r]
        w_init = x0 @ self._state_in
        # each filter's state before the next row, ``pole * w[k-1]`` (lfilter's zi)
        states = [
            np.array([pole * w])
            for pole, w in zip(poles, [*w_init[: 2 * nc].view(complex), *w_init[2 * nc :]])
        ]
        starts = range(0, L, _MODAL_BLOCK_ROWS)
        for start in reversed(starts) if reverse else starts:
            stop = min(start + _MODAL_BLOCK_ROWS, L)
            rows = u[start:stop][::-1] if reverse else u[start:stop]
            # (n_modes, rows) mode inputs, one contiguous row per mode (a complex one as
            # its real and imaginary rows)
            modes = _columns_times(rows, self._input_in)
            for i, pole in enumerate(poles):
                if i < nc:
                    drive = modes[2 * i] + 1j * modes[2 * i + 1]
                    filtered, states[i] = _first_order_block(pole, drive, states[i])
                    modes[2 * i], modes[2 * i + 1] = filtered.real, filtered.imag
                else:
                    j = nc + i
                    modes[j], states[i] = _first_order_block(pole, modes[j], states[i])
            if reverse:
                out[start:stop] = rows_times(modes.T, self._modes_out)[::-1]
            else:
                rows_times(modes.T, self._modes_out, out=out[start:stop])
        return out

    def _run_schur(self, u: np.ndarray, x0: np.ndarray) -> np.ndarray:
        n, L = self.n_states, u.shape[0]
        T = self._T
        drive = self._UHB @ u.T  # (n, L): inputs in the Schur basis w = Uᴴ x
        w_init = self._UH @ x0
        W = np.empty((n, L), dtype=complex)
        shifted = np.empty(L, dtype=complex)
        # T is upper triangular: component i depends only on components j > i, so the
        # last component is a first-order filter of its input; each solved component
        # then feeds T[:i, i] times its one-step-delayed sequence into the ones above it.
        for i in range(n - 1, -1, -1):
            W[i] = _first_order(T[i, i], drive[i], w_init[i])
            if i:
                shifted[0] = w_init[i]
                shifted[1:] = W[i, :-1]
                drive[:i] += T[:i, i, None] * shifted[None, :]
        return (self._U @ W).real.T

    def _run_loop(self, u: np.ndarray, x0: np.ndarray) -> np.ndarray:
        forcing = u @ self._B.T
        states = np.empty((u.shape[0], self.n_states))
        x = np.array(x0, dtype=float)
        for k in range(u.shape[0]):
            x = self._A @ x + forcing[k]
            states[k] = x
        return states
