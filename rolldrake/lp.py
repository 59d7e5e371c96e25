"""Block-separable linear programs solved in one `MathematicalProgram`.

Condition 3 needs 2 I_M small LPs (eq. 21) plus a few companions. Each block
has its own variables and its own objective, so maximizing the sum of the
block objectives solves every block at once; one CLP call replaces 2 I_M.
Blocks are written into dense block-diagonal chunks of bounded size.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.solvers import ClpSolver, MathematicalProgram, SolutionResult

_CHUNK_ENTRIES = 250_000
_SOLVER = None


def _solver() -> ClpSolver:
    global _SOLVER
    if _SOLVER is None:
        _SOLVER = ClpSolver()
    return _SOLVER


@dataclass
class Block:
    """maximize c.x  s.t.  A_eq x = b_eq,  A_in x >= b_in,  lb <= x <= ub."""

    A_eq: np.ndarray
    b_eq: np.ndarray
    A_in: np.ndarray
    b_in: np.ndarray
    lb: np.ndarray
    ub: np.ndarray
    c: np.ndarray

    @property
    def size(self) -> int:
        return self.lb.shape[0]


class LPStatus:
    OPTIMAL = "optimal"
    INFEASIBLE = "infeasible"
    UNBOUNDED = "unbounded"


def solve_blocks(blocks: list[Block]) -> tuple[str, list[np.ndarray]]:
    """Solve all blocks in one program; returns (status, per-block solutions)."""
    total = sum(b.size for b in blocks)
    prog = MathematicalProgram()
    x = prog.NewContinuousVariables(total, "x")
    offsets = np.cumsum([0] + [b.size for b in blocks])
    start = 0
    while start < len(blocks):
        stop, rows, cols = start, 0, 0
        while stop < len(blocks):
            b = blocks[stop]
            r = rows + b.A_eq.shape[0] + b.A_in.shape[0]
            if stop > start and r * (cols + b.size) > _CHUNK_ENTRIES:
                break
            rows, cols = r, cols + b.size
            stop += 1
        _add_chunk(prog, x[offsets[start] : offsets[stop]], blocks[start:stop])
        start = stop
    prog.AddBoundingBoxConstraint(
        np.concatenate([b.lb for b in blocks]), np.concatenate([b.ub for b in blocks]), x
    )
    prog.AddLinearCost(-np.concatenate([b.c for b in blocks]), 0.0, x)
    result = _solver().Solve(prog)
    status = result.get_solution_result()
    if status == SolutionResult.kSolutionFound:
        sol = result.GetSolution(x)
        return LPStatus.OPTIMAL, [sol[offsets[k] : offsets[k + 1]] for k in range(len(blocks))]
    if status == SolutionResult.kUnbounded:
        return LPStatus.UNBOUNDED, []
    if status in (SolutionResult.kInfeasibleConstraints, SolutionResult.kInfeasibleOrUnbounded):
        return LPStatus.INFEASIBLE, []
    raise RuntimeError(f"CLP failed on a Condition 3 program: {status}")


def _add_chunk(prog, xs, blocks):
    n_eq = sum(b.A_eq.shape[0] for b in blocks)
    n_in = sum(b.A_in.shape[0] for b in blocks)
    A_eq, A_in = np.zeros((n_eq, len(xs))), np.zeros((n_in, len(xs)))
    re = ri = c = 0
    for b in blocks:
        A_eq[re : re + b.A_eq.shape[0], c : c + b.size] = b.A_eq
        A_in[ri : ri + b.A_in.shape[0], c : c + b.size] = b.A_in
        re, ri, c = re + b.A_eq.shape[0], ri + b.A_in.shape[0], c + b.size
    if n_eq:
        prog.AddLinearEqualityConstraint(A_eq, np.concatenate([b.b_eq for b in blocks]), xs)
    if n_in:
        prog.AddLinearConstraint(A_in, np.concatenate([b.b_in for b in blocks]), np.full(n_in, np.inf), xs)
