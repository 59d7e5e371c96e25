"""Block-separable linear programs solved in one `MathematicalProgram`.

Condition 3 needs 2 I_M small LPs (eq. 21) plus a few companions. Each block
has its own variables and its own objective, so maximizing the sum of the
block objectives solves every block at once; one CLP call replaces 2 I_M.
Blocks are written into dense block-diagonal chunks of bounded size.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.solvers import ClarabelSolver, ClpSolver, MathematicalProgram, SolutionResult

_CHUNK_ENTRIES = 250_000
_SOLVER = None


def _solver() -> ClpSolver:
    global _SOLVER
    if _SOLVER is None:
        _SOLVER = ClpSolver()
    return _SOLVER


@dataclass
class Block:
    """maximize c.x  s.t.  A_eq x = b_eq,  A_in x >= b_in,  lb <= x <= ub,
    repeated `copies` times with b_eq[k] for copy k (then b_eq is 2-D)."""

    A_eq: np.ndarray
    b_eq: np.ndarray
    A_in: np.ndarray
    b_in: np.ndarray
    lb: np.ndarray
    ub: np.ndarray
    c: np.ndarray
    copies: int = 1

    @property
    def size(self) -> int:
        return self.copies * self.lb.shape[0]

    @property
    def rows(self) -> int:
        return self.copies * (self.A_eq.shape[0] + self.A_in.shape[0])

    def stacked(self, b_eqs: np.ndarray) -> list[Block]:
        """Copies of this block, copy k with b_eq = b_eqs[k], grouped so that a
        group's dense block-diagonal matrix has at most _CHUNK_ENTRIES entries."""
        per = max(1, int(np.sqrt(_CHUNK_ENTRIES / max(self.rows * self.size, 1))))
        return [
            Block(
                self.A_eq, b_eqs[k : k + per], self.A_in, self.b_in, self.lb, self.ub, self.c, len(b_eqs[k : k + per])
            )
            for k in range(0, len(b_eqs), per)
        ]

    def tiled(self, v: np.ndarray) -> np.ndarray:
        return np.tile(v, self.copies) if self.copies > 1 else v


class LPStatus:
    OPTIMAL = "optimal"
    INFEASIBLE = "infeasible"
    UNBOUNDED = "unbounded"


def solve_blocks(blocks: list[Block]) -> tuple[str, list[np.ndarray]]:
    """Solve all blocks; returns (status, per-block solutions).

    Consecutive blocks share one MathematicalProgram (one dense block-diagonal
    constraint of at most _CHUNK_ENTRIES entries); larger sets are split over
    several programs. Small programs are cached by the shapes of their blocks:
    the same grasp shape again only updates the coefficients of the bindings.
    The status is infeasible (or unbounded) if any program is."""
    sols = []
    for ch in _chunks(blocks):
        status, part = _solve_program(ch)
        if status != LPStatus.OPTIMAL:
            return status, []
        sols.extend(part)
    return LPStatus.OPTIMAL, sols


_CACHE: dict = {}
_CACHE_SIZE = 16
_CACHE_MAX_ENTRIES = 20_000


#: The last large program and the matrices it was built from: the direction
#: LPs of a large grasp share A_eq and A_in and differ in b_eq only, so they
#: reuse one program (only its bounds change) instead of building 2 I_M.
_LARGE: list = [None, None]


def _solve_program(chunk: list[Block]):
    refs, program = _LARGE
    if (
        program is not None
        and len(refs) == len(chunk)
        and all(a is b.A_eq and i is b.A_in and n == b.copies for (a, i, n), b in zip(refs, chunk))
    ):
        cached = program
        lo, hi = _chunk_bounds(chunk)
        if cached[1] is not None:
            cached[1].evaluator().set_bounds(lo, hi)
    else:
        A, lo, hi = _chunk_matrix(chunk)
        key = tuple((b.A_eq.shape, b.A_in.shape, b.copies) for b in chunk)
        cached = _CACHE.pop(key, None)
        if cached is None:
            cached = _build(A.shape[1], A, lo, hi)
        else:
            prog, linear, bbox, cost = cached
            if linear is not None:
                linear.evaluator().UpdateCoefficients(A, lo, hi)
        if A.size <= _CACHE_MAX_ENTRIES:
            _CACHE[key] = cached  # most recently used last
            while len(_CACHE) > _CACHE_SIZE:
                _CACHE.pop(next(iter(_CACHE)))
        else:
            _LARGE[:] = [[(b.A_eq, b.A_in, b.copies) for b in chunk], cached]
    prog, linear, bbox, cost = cached
    bbox.evaluator().set_bounds(
        np.concatenate([b.tiled(b.lb) for b in chunk]), np.concatenate([b.tiled(b.ub) for b in chunk])
    )
    cost.evaluator().UpdateCoefficients(-np.concatenate([b.tiled(b.c) for b in chunk]), 0.0)
    result = _solver().Solve(prog)
    status = result.get_solution_result()
    if status == SolutionResult.kSolverSpecificError:
        # CLP gives up on a few badly scaled programs (e.g. a symmetric Fig. 3(a)
        # grasp at 220 / -40 deg); Drake's interior-point Clarabel solves the same program
        result = ClarabelSolver().Solve(prog)
        status = result.get_solution_result()
    if status == SolutionResult.kSolutionFound:
        sol = result.get_x_val()
        offsets = np.cumsum([0] + [b.size for b in chunk])
        return LPStatus.OPTIMAL, [sol[offsets[k] : offsets[k + 1]] for k in range(len(chunk))]
    if status == SolutionResult.kUnbounded:
        return LPStatus.UNBOUNDED, []
    if status in (SolutionResult.kInfeasibleConstraints, SolutionResult.kInfeasibleOrUnbounded):
        return LPStatus.INFEASIBLE, []
    raise RuntimeError(f"CLP and Clarabel failed on a Condition 3 program: {status}")


def _chunks(blocks: list[Block]) -> list[list[Block]]:
    """Consecutive blocks grouped so each dense chunk stays below _CHUNK_ENTRIES."""
    chunks, current, rows, cols = [], [], 0, 0
    for b in blocks:
        r = rows + b.rows
        if current and r * (cols + b.size) > _CHUNK_ENTRIES:
            chunks.append(current)
            current, rows, cols = [], 0, 0
            r = b.rows
        current.append(b)
        rows, cols = r, cols + b.size
    chunks.append(current)
    return chunks


def _build(total, A, lo, hi):
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(total, "x")
    linear = prog.AddLinearConstraint(A, lo, hi, x) if A.shape[0] else None
    bbox = prog.AddBoundingBoxConstraint(np.zeros(total), np.zeros(total), x)
    cost = prog.AddLinearCost(np.zeros(total), 0.0, x)
    return prog, linear, bbox, cost


def _chunk_bounds(blocks):
    """lo, hi of `_chunk_matrix` without the matrix."""
    lo, hi = [], []
    for b in blocks:
        n, ni = b.copies, b.A_in.shape[0]
        beq = np.reshape(b.b_eq, (n, -1))
        lo.append(np.hstack([beq, np.tile(b.b_in, (n, 1))]).ravel())
        hi.append(np.hstack([beq, np.full((n, ni), np.inf)]).ravel())
    return np.concatenate(lo), np.concatenate(hi)


def _chunk_matrix(blocks):
    """Dense block-diagonal rows of a chunk: per copy, equality rows (lo = hi)
    then >= rows."""
    rows = sum(b.rows for b in blocks)
    A = np.zeros((rows, sum(b.size for b in blocks)))
    lo, hi = np.empty(rows), np.empty(rows)
    r = c = 0
    for b in blocks:
        n, ne, ni, nv = b.copies, b.A_eq.shape[0], b.A_in.shape[0], b.lb.shape[0]
        view = A[r : r + b.rows, c : c + b.size].reshape(n, ne + ni, n, nv)
        k = np.arange(n)
        view[k, :ne, k, :] = b.A_eq
        view[k, ne:, k, :] = b.A_in
        lv, hv = lo[r : r + b.rows].reshape(n, ne + ni), hi[r : r + b.rows].reshape(n, ne + ni)
        lv[:, :ne] = hv[:, :ne] = b.b_eq
        lv[:, ne:] = b.b_in
        hv[:, ne:] = np.inf
        r, c = r + b.rows, c + b.size
    return A, lo, hi
