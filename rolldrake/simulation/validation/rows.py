"""The row model of the validation report: one `Row` per comparison of a
prediction with a measurement, and the builders the topics use to make one
from two signals (`series_row`, `bounded_row`), from a single value
(`value_row`) or from a yes/no outcome (`outcome_row`), and `measured_row`
for a difference that is reported with no verdict.

A row's kind is fixed before its run: "verdict" (a prediction with a
tolerance: it passes or fails, and a failing one makes `rolldrake validate`
exit 1) or "measured" (a quantity the theory does not model, reported next to
the rigid model's value; no tolerance, never counted). Nothing is attached to
a row because it failed.

A verdict's tolerance is the sum of its error budget (`budget`: (term, value)
pairs in the row's unit, each a named number fixed before the run: time step,
sampling, compliance, fitting window, solver tolerance; `budget_of`). Every
builder takes `budget=` in place of `tolerance=`; a row built with
`tolerance=` alone has an empty budget (accepted, shown as "-")."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: an error budget: (term, value) pairs, the value in the row's unit; the tolerance is their sum
Budget = tuple[tuple[str, float], ...]


def budget_of(terms) -> Budget:
    """A budget from a dict or pairs of (term, value), the values as floats."""
    items = terms.items() if isinstance(terms, dict) else terms
    return tuple((str(k), float(v)) for k, v in items)


def _tolerance(tolerance, budget) -> tuple[float, Budget]:
    """(tolerance, budget): the budget's sum when one is given (then `tolerance` must be None)."""
    if budget:
        if tolerance is not None:
            raise ValueError("give a row a budget or a tolerance, not both")
        b = budget_of(budget)
        return float(sum(v for _, v in b)), b
    if tolerance is None:
        raise ValueError("a verdict row needs a budget or a tolerance")
    return tolerance, ()


def budget_text(budget) -> str:
    """'term value + term value' (the report's budget column), '-' for none."""
    return " + ".join(f"{k} {v:.3g}" for k, v in budget) if budget else "-"


@dataclass(frozen=True, kw_only=True)
class Row:
    """One comparison. For a time series, `predicted` and `measured` are the
    two signals at the sample where the measured one is largest, and `error`
    is the largest difference over the run, which `tolerance` bounds."""

    topic: str
    name: str
    predicted: float
    measured: float
    tolerance: float
    passed: bool | None  # None for a "measured" row: it has no verdict
    error: float | None = None
    unit: str = ""
    contact_model: str = ""
    note: str = ""
    kind: str = "verdict"  # or "measured" (docs/decisions/validation-tolerances.md)
    budget: Budget = ()  # (term, value) pairs whose sum is `tolerance`; () for a row not yet budgeted

    @property
    def failed(self) -> bool:
        """A row with a verdict that did not pass (a measured row never fails)."""
        return self.kind == "verdict" and not self.passed


def series_row(topic, name, predicted, measured, *, tolerance=None, budget=(), unit, contact_model, note="") -> Row:
    """Two signals of a run: passed when their largest difference is within `tolerance` (or the budget's sum)."""
    tolerance, budget = _tolerance(tolerance, budget)
    predicted, measured = np.asarray(predicted, float), np.asarray(measured, float)
    k = int(np.argmax(np.abs(measured)))
    err = float(np.max(np.abs(predicted - measured)))
    return Row(
        topic=topic,
        name=name,
        predicted=float(predicted[k]),
        measured=float(measured[k]),
        tolerance=float(tolerance),
        passed=bool(err <= tolerance),
        error=err,
        unit=unit,
        contact_model=contact_model,
        note=note,
        budget=budget,
    )


def bounded_row(topic, name, predicted, measured, *, tolerance, unit, contact_model, note="") -> Row:
    """series_row with a tolerance per sample (passed when every error is within its own);
    shown: the tolerance at the sample nearest to failing, with its error."""
    predicted, measured, tol = (np.asarray(a, float) for a in (predicted, measured, tolerance))
    err = np.abs(predicted - measured)
    k, worst = int(np.argmax(np.abs(measured))), int(np.argmax(err / tol))
    return Row(
        topic=topic,
        name=name,
        predicted=float(predicted[k]),
        measured=float(measured[k]),
        tolerance=float(tol[worst]),
        passed=bool(np.all(err <= tol)),
        error=float(err[worst]),
        unit=unit,
        contact_model=contact_model,
        note=note,
    )


def value_row(topic, name, predicted, measured, *, tolerance=None, budget=(), unit, contact_model, note="") -> Row:
    """One predicted value against one measured: passed when they differ by at most `tolerance` (or the budget's)."""
    tolerance, budget = _tolerance(tolerance, budget)
    err = abs(measured - predicted)
    return Row(
        topic=topic,
        name=name,
        predicted=float(predicted),
        measured=float(measured),
        tolerance=float(tolerance),
        passed=bool(err <= tolerance),
        error=float(err),
        unit=unit,
        contact_model=contact_model,
        note=note,
        budget=budget,
    )


def outcome_row(topic, name, predicted: bool, measured: bool, *, contact_model, note="") -> Row:
    """A yes/no outcome (1: it happens, 0: it does not): passed when the prediction is what happened."""
    return Row(
        topic=topic,
        name=name,
        predicted=float(predicted),
        measured=float(measured),
        tolerance=0.0,
        passed=bool(bool(predicted) == bool(measured)),
        contact_model=contact_model,
        note=note,
    )


def measured_row(topic, name, predicted, measured, *, unit, contact_model, note="") -> Row:
    """A measured difference from the rigid model's value, with no verdict
    (`passed` None, no tolerance): the theory does not model what makes it;
    shown in the report, outside its counts. For a series, the values at the
    sample where the measured one is largest and the largest difference."""
    predicted, measured = np.atleast_1d(np.asarray(predicted, float)), np.atleast_1d(np.asarray(measured, float))
    k = int(np.argmax(np.abs(measured)))
    return Row(
        topic=topic,
        name=name,
        predicted=float(predicted[k]),
        measured=float(measured[k]),
        tolerance=float("nan"),
        passed=None,
        error=float(np.max(np.abs(predicted - measured))),
        unit=unit,
        contact_model=contact_model,
        note=note,
        kind="measured",
    )
