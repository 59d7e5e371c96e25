"""The row model of the validation report: one `Row` per comparison of a
prediction with a measurement, and the builders the topics use to make one
from two signals (`series_row`, `bounded_row`), from a single value
(`value_row`) or from a yes/no outcome (`outcome_row`), and `measured_row`
for a difference that is reported with no verdict.

A row's kind is fixed before its run: "verdict" (a prediction with a
tolerance: it passes or fails, and a failing one makes `rolldrake validate`
exit 1) or "measured" (a quantity the theory does not model, reported next to
the rigid model's value; no tolerance, never counted). Nothing is attached to
a row because it failed."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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

    @property
    def failed(self) -> bool:
        """A row with a verdict that did not pass (a measured row never fails)."""
        return self.kind == "verdict" and not self.passed


def series_row(topic, name, predicted, measured, *, tolerance, unit, contact_model, note="") -> Row:
    """Two signals of a run: passed when their largest difference is within `tolerance`."""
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


def value_row(topic, name, predicted, measured, *, tolerance, unit, contact_model, note="") -> Row:
    """One predicted value against one measured: passed when they differ by at most `tolerance`."""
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
