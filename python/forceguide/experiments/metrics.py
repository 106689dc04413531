"""Metrics computed from logged signals: estimation error, correlation, delay, path deviation."""
from __future__ import annotations

import numpy as np

__all__ = ["nrmse", "correlation", "delay_by_xcorr", "estimation_metrics"]


def nrmse(estimate: np.ndarray, truth: np.ndarray) -> float:
    """RMS of the error over the RMS of the true signal (0 = perfect, 1 = as large as the signal)."""
    estimate, truth = np.asarray(estimate, float), np.asarray(truth, float)
    scale = np.sqrt(np.mean(truth ** 2))
    return float(np.sqrt(np.mean((estimate - truth) ** 2)) / scale) if scale > 0 else float("nan")


def correlation(a: np.ndarray, b: np.ndarray) -> float:
    """Pearson correlation coefficient."""
    a, b = np.asarray(a, float) - np.mean(a), np.asarray(b, float) - np.mean(b)
    denom = np.sqrt(np.sum(a * a) * np.sum(b * b))
    return float(np.sum(a * b) / denom) if denom > 0 else float("nan")


def delay_by_xcorr(truth: np.ndarray, estimate: np.ndarray, dt: float, max_lag: float = 0.2) -> float:
    """Delay of ``estimate`` behind ``truth`` [s]: the lag of the cross-correlation peak of the
    mean-removed signals, searched within +-max_lag (positive: the estimate is late)."""
    x = np.asarray(truth, float) - np.mean(truth)
    y = np.asarray(estimate, float) - np.mean(estimate)
    n, max_k = len(x), int(round(max_lag / dt))
    lags = np.arange(-max_k, max_k + 1)
    scores = np.array([np.dot(x[: n - k], y[k:]) if k >= 0 else np.dot(x[-k:], y[: n + k]) for k in lags])
    return float(lags[int(np.argmax(scores))] * dt)


def estimation_metrics(truth: np.ndarray, estimate: np.ndarray, dt: float) -> dict[str, float]:
    return {"nrmse": nrmse(estimate, truth), "correlation": correlation(estimate, truth),
            "delay_s": delay_by_xcorr(truth, estimate, dt)}
