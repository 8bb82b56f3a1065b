"""contrail: contraction-based robust tracking control from Python.

The C++ library behind the ``contrail`` command-line tool, for uncertain,
fully-actuated mechanical systems ``R u = N(q) qdd + C(q, qd) qd + G(q)``
(eq. (4) of Zhang, He et al., IEEE Access 8, 2020). Load a scenario, run its
controllers, hold the results as numpy arrays, call a controller in your own
loop, run Monte Carlo, certify and rate studies. See docs/python.md.

    import contrail
    scenario = contrail.load_scenario()            # the paper's example
    results = contrail.run(scenario)               # {"cbr": RunResult, "lbr": ...}
    results["cbr"].e                               # tracking error, (T, n)

SI units throughout: seconds, metres, radians, kilograms, newtons (metres).
"""

from __future__ import annotations

import json as _json
import math as _math
import os as _os
import sys as _sys
import time as _time
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as _np

from ._contrail import (  # noqa: F401  (re-exported)
    Controller,
    Error,
    Model,
    NumericalError,
    Scenario,
    ScenarioError,
    TruePlant,
    __version__,
    default_scenario_yaml,
    mujoco_version,
)
from . import _contrail

__all__ = [
    "Controller",
    "Error",
    "Model",
    "MonteCarloResult",
    "NumericalError",
    "RunResult",
    "Scenario",
    "ScenarioError",
    "TruePlant",
    "certify",
    "default_scenario_yaml",
    "load_scenario",
    "montecarlo",
    "mujoco_version",
    "rate",
    "run",
    "sweep",
    "tune",
]

ScenarioLike = Union[Scenario, str, "_os.PathLike[str]", Mapping[str, Any], None]


# --- scenarios ---------------------------------------------------------------------------------


def _override_value(value: Any) -> str:
    """The text of an override value: YAML flow syntax (JSON is a subset of it)."""
    if isinstance(value, str):
        return value
    if isinstance(value, _np.ndarray):
        value = value.tolist()
    if isinstance(value, _np.generic):
        value = value.item()
    if isinstance(value, float) and not _math.isfinite(value):
        return ".nan" if _math.isnan(value) else (".inf" if value > 0 else "-.inf")
    try:
        return _json.dumps(value, default=_json_default)
    except (TypeError, ValueError) as exc:
        raise ScenarioError(f"overrides: cannot express {value!r} as YAML: {exc}") from None


def _overrides(overrides: Optional[Union[Mapping[str, Any], Iterable[str]]]) -> List[str]:
    if overrides is None:
        return []
    if isinstance(overrides, Mapping):
        out = []
        for key, value in overrides.items():
            if not isinstance(key, str) or not key:
                raise ScenarioError(f"overrides: keys are dotted key paths (strings), got {key!r}")
            out.append(f"{key}={_override_value(value)}")
        return out
    if isinstance(overrides, str):
        raise ScenarioError("overrides: give a dict {'key.path': value} or a list of 'key.path=value' strings")
    return [str(o) for o in overrides]


def load_scenario(
    source: ScenarioLike = None,
    overrides: Optional[Union[Mapping[str, Any], Iterable[str]]] = None,
) -> Scenario:
    """Loads and validates a scenario (the format of docs/scenario-format.md).

    ``source`` is one of:

    * ``None``: the built-in default, the paper's example (examples/paper_cart_pendulum.yaml);
    * a path (``str`` or ``os.PathLike``) to a YAML file;
    * YAML text (a ``str`` with a newline in it);
    * a ``dict`` with the same structure as the file;
    * a :class:`Scenario` (returned as is, or reloaded with the overrides).

    ``overrides`` maps dotted key paths to values, like the CLI's ``--set``:
    ``{"controllers.cbr.J": 200, "simulation.horizon": 5}``; list indices are
    path components (``"controllers.0.J"`` where the file uses a list).

    Raises :class:`ScenarioError` with the CLI's located message
    (``FILE:LINE:COL: key.path: what (expected)``) for anything invalid.
    """
    ov = _overrides(overrides)
    if source is None:
        return _contrail._load_string(default_scenario_yaml(), "<built-in>", ov)
    if isinstance(source, Scenario):
        if not ov:
            return source
        return _contrail._load_string(source.yaml, source.source, ov)
    if isinstance(source, Mapping):
        try:
            text = _to_yaml(source)
        except (TypeError, ValueError) as exc:
            raise ScenarioError(f"<dict>: cannot express the scenario as YAML: {exc}") from None
        return _contrail._load_string(text, "<dict>", ov)
    if isinstance(source, _os.PathLike):
        return _contrail._load_file(_os.fspath(source), ov)
    if isinstance(source, str):
        if "\n" in source:
            return _contrail._load_string(source, "<string>", ov)
        return _contrail._load_file(source, ov)
    raise ScenarioError(
        f"load_scenario: expected None, a path, YAML text, a dict or a Scenario, got {type(source).__name__}"
    )


def _to_yaml(value: Any, indent: int = 0) -> str:
    """Block-style YAML for nested dicts and lists (scalars and lists of scalars
    in JSON, which YAML reads as is), one key a line, so that an error's
    line:column points at the key of the dict."""
    pad = " " * indent
    if isinstance(value, Mapping):
        if not value:
            return pad + "{}\n"
        out = []
        for k, v in value.items():
            key = _json.dumps(str(k)) if not isinstance(k, str) or not k.replace("_", "").replace(".", "").isalnum() else k
            if _is_block(v):
                out.append(f"{pad}{key}:\n" + _to_yaml(v, indent + 2))
            else:
                out.append(f"{pad}{key}: {_json.dumps(v, default=_json_default)}\n")
        return "".join(out)
    if isinstance(value, (list, tuple)) and _is_block(value):
        out = []
        for v in value:
            if _is_block(v):
                body = _to_yaml(v, indent + 2)
                out.append(pad + "- " + body[indent + 2 :])
            else:
                out.append(f"{pad}- {_json.dumps(v, default=_json_default)}\n")
        return "".join(out)
    return pad + _json.dumps(value, default=_json_default) + "\n"


def _is_block(value: Any) -> bool:
    """Dicts, and lists holding a dict, are written in block style."""
    if isinstance(value, Mapping):
        return bool(value)
    if isinstance(value, (list, tuple)):
        return any(isinstance(v, Mapping) for v in value)
    return False


def _json_default(value: Any) -> Any:
    if isinstance(value, _np.ndarray):
        return value.tolist()
    if isinstance(value, _np.generic):
        return value.item()
    raise TypeError(f"{type(value).__name__} is not a YAML value")


def _scenario(scenario: ScenarioLike) -> Scenario:
    return scenario if isinstance(scenario, Scenario) else load_scenario(scenario)


# --- progress ----------------------------------------------------------------------------------


class _ProgressBar:
    """A one-line progress bar on stderr (a notebook shows it under the cell)."""

    def __init__(self, stream: Any = None) -> None:
        self.stream = stream if stream is not None else _sys.stderr
        self.last = 0.0
        self.width = 0

    def __call__(self, p: Dict[str, Any]) -> None:
        if p["message"]:
            self._clear()
            self.stream.write(p["message"] + "\n")
            self.stream.flush()
            return
        now = _time.monotonic()
        if now - self.last < 0.2 and p["fraction"] < 1.0:
            return
        self.last = now
        filled = int(30 * min(1.0, max(0.0, p["fraction"])))
        text = f"{p['study']}"
        if p["item"]:
            text += f" {p['item']}"
        text += f" [{'#' * filled}{'.' * (30 - filled)}] {100 * p['fraction']:5.1f}%"
        if p["total"]:
            text += f" {p['done']}/{p['total']}"
            if p["done"] and p["elapsed_s"] > 0:
                rate = p["done"] / p["elapsed_s"]
                eta = (p["total"] - p["done"]) / rate
                text += f" ({rate:.1f}/s, {eta:.0f} s left)"
        self.stream.write("\r" + text.ljust(self.width))
        self.width = len(text)
        self.stream.flush()

    def _clear(self) -> None:
        if self.width:
            self.stream.write("\r" + " " * self.width + "\r")
            self.width = 0

    def close(self) -> None:
        if self.width:
            self.stream.write("\n")
            self.stream.flush()
            self.width = 0


def _progress(progress: Union[bool, Callable[[Dict[str, Any]], None], None]) -> Any:
    if progress is None or progress is False:
        return None
    if progress is True:
        return _ProgressBar()
    if callable(progress):
        return progress
    raise TypeError("progress: expected a bool or a callable taking a dict")


def _call_with_progress(fn: Callable[[Any], Any], progress: Any) -> Any:
    cb = _progress(progress)
    try:
        return fn(cb)
    finally:
        if isinstance(cb, _ProgressBar):
            cb.close()


# --- run ---------------------------------------------------------------------------------------


class RunResult:
    """One controller's run: the trajectory as numpy arrays, its status and metrics.

    Arrays (read-only views of the C++ recording, one row per output sample):
    ``t`` (T,) [s]; ``q``, ``dq`` (T, n) the true plant's state; ``qr``, ``dqr``
    the reference; ``e = q - qr``, ``de = dq - dqr``; ``u`` the commanded input
    [N or N m]; ``u_applied`` the input the plant applied where it may differ
    (input limits, actuator ranges; else None). ``data`` is the whole table,
    (T, 1 + 7n) or (T, 1 + 8n), in the column order of trajectory.csv (``columns``).
    """

    def __init__(self, raw: Dict[str, Any]) -> None:
        self.name: str = raw["name"]
        self.type: str = raw["type"]
        self.status: str = raw["status"]
        self.message: str = raw["message"]
        self.t_end: float = raw["t_end"]
        self.coordinate_names: List[str] = list(raw["coordinate_names"])
        self.coordinate_units: List[str] = list(raw["coordinate_units"])
        self.summary: Dict[str, Any] = _json.loads(raw["summary_json"])
        self.data: _np.ndarray = raw["data"]
        n = len(self.coordinate_names)
        self.dof = n
        d = self.data
        self.t = d[:, 0]
        self.q, self.dq = d[:, 1 : 1 + n], d[:, 1 + n : 1 + 2 * n]
        self.qr, self.dqr = d[:, 1 + 2 * n : 1 + 3 * n], d[:, 1 + 3 * n : 1 + 4 * n]
        self.e, self.de = d[:, 1 + 4 * n : 1 + 5 * n], d[:, 1 + 5 * n : 1 + 6 * n]
        self.u = d[:, 1 + 6 * n : 1 + 7 * n]
        self.u_applied: Optional[_np.ndarray] = d[:, 1 + 7 * n : 1 + 8 * n] if d.shape[1] > 1 + 7 * n else None
        inertia = _np.asarray(raw["inertia"]).reshape(-1, 3)
        #: ||N^(q(t))|| and ||N(q(t))|| along the run (Assumption 1), columns t, true, nominal.
        self.inertia: _np.ndarray = inertia

    @property
    def ok(self) -> bool:
        """True when the run reached the horizon."""
        return self.status == "ok"

    @property
    def metrics(self) -> Dict[str, Any]:
        """The run metrics of summary.json (RMS and max error per coordinate, peak input, ...)."""
        return self.summary.get("metrics", {})

    @property
    def contraction(self) -> Dict[str, Any]:
        """The contraction figures of summary.json (rate in the metric, spectral abscissa, metric)."""
        return self.summary.get("contraction", {})

    @property
    def columns(self) -> List[str]:
        """Column names of ``data``: t, q_1..q_n, dq_*, qr_*, dqr_*, e_*, de_*, u_* (and u_applied_*)."""
        n = self.dof
        cols = ["t"]
        prefixes = ["q", "dq", "qr", "dqr", "e", "de", "u"] + (["u_applied"] if self.u_applied is not None else [])
        for prefix in prefixes:
            cols += [f"{prefix}_{i}" for i in range(1, n + 1)]
        return cols

    def to_pandas(self) -> Any:
        """The trajectory as a pandas DataFrame indexed by t (needs pandas)."""
        try:
            import pandas as pd  # type: ignore
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise ImportError("RunResult.to_pandas needs pandas (Debian: python3-pandas)") from exc
        return pd.DataFrame(self.data, columns=self.columns).set_index("t")

    def __repr__(self) -> str:
        return (
            f"<contrail.RunResult '{self.name}' ({self.type}): {self.status}, t_end = {self.t_end:g} s, "
            f"{len(self.t)} samples>"
        )


def run(
    scenario: ScenarioLike = None,
    *,
    controllers: Optional[Sequence[str]] = None,
    threads: int = 0,
    out: Optional[Union[str, "_os.PathLike[str]"]] = None,
    figures: bool = True,
    progress: Union[bool, Callable[[Dict[str, Any]], None], None] = False,
) -> Dict[str, RunResult]:
    """Runs the scenario's controllers (or those named) and returns {name: RunResult}.

    The same run as ``contrail run``: the same trajectory to the last digit.
    ``threads``: worker threads, the controllers simulated at once (0: the machine's cores). With
    ``out``, also writes the CLI's output folder (trajectory.csv, summary.json,
    assumptions.csv per controller, scenario.yaml, and with ``figures`` the
    figures), atomically. ``progress``: True for a progress bar on stderr, or a
    callable receiving dicts (study, item, fraction, done, total, elapsed_s,
    message). The GIL is released while it runs; Ctrl-C stops it
    (KeyboardInterrupt, nothing written).
    """
    s = _scenario(scenario)
    names = list(controllers) if controllers is not None else None
    raw = _call_with_progress(
        lambda cb: _contrail._run(s, names, int(threads), _os.fspath(out) if out is not None else "", figures, cb),
        progress,
    )
    return {r["name"]: RunResult(r) for r in raw}


# --- Monte Carlo -------------------------------------------------------------------------------


def _stats(values: _np.ndarray) -> Dict[str, Any]:
    v = values[_np.isfinite(values)]
    if v.size == 0:
        return {"count": 0, "mean": None, "median": None, "p95": None, "max": None}
    return {
        "count": int(v.size),
        "mean": float(_math.fsum(v) / v.size),
        "median": float(_np.percentile(v, 50)),
        "p95": float(_np.percentile(v, 95)),
        "max": float(v.max()),
    }


class MonteCarloResult:
    """A Monte Carlo study's samples (one row per sample and controller) and summary.

    ``samples`` is a dict of numpy arrays in the column order of the CLI's
    samples.csv (``columns``): index, state (the generator state, an unsigned
    64-bit integer; samples.csv writes it in hex), controller, the drawn
    parameters, q0_i/dq0_i with a spread, status, t_end, then the metrics
    (NaN for a sample that did not finish). ``summary`` has, per controller,
    samples, ok, success_rate, per metric count/mean/median/p95/max over the
    finished samples (the definitions of summary.json) and the worst sample.
    """

    def __init__(self, raw: Dict[str, Any], options: Dict[str, Any]) -> None:
        self.columns: List[str] = list(raw["columns"])
        arrays = raw["arrays"]
        self.samples: Dict[str, _np.ndarray] = {}
        for c in self.columns:
            a = arrays[c]
            self.samples[c] = _np.asarray(a) if not isinstance(a, list) else _np.array(a, dtype=str)
        self.metric_columns: List[str] = list(raw["metric_columns"])
        self.completed: int = raw["completed"]
        self.requested: int = raw["requested"]
        self.partial: bool = raw["partial"]
        #: The index range run, [first, last): ``last`` is one past the last sample
        #: (summary.json's ``study.last`` is the last sample itself, ``last - 1``).
        self.first: int = raw["first"]
        self.last: int = raw["last"]
        self.wall_time_s: float = raw["wall_time_s"]
        self.contraction_metrics: Dict[str, Optional[_np.ndarray]] = dict(raw["contraction_metrics"])
        self.envelopes: Dict[str, Dict[str, _np.ndarray]] = dict(raw["envelopes"])
        self.parameters = [tuple(p) for p in raw["parameters"]]
        self.options = options
        self.summary: Dict[str, Any] = self._summarize()

    def controller(self, name: str) -> Dict[str, _np.ndarray]:
        """The rows of one controller, as a dict of arrays."""
        mask = self.samples["controller"] == name
        if not mask.any():
            raise ScenarioError(f"montecarlo: no controller named '{name}' in the study")
        return {c: v[mask] for c, v in self.samples.items()}

    def _summarize(self) -> Dict[str, Any]:
        out: Dict[str, Any] = {}
        names = list(dict.fromkeys(self.samples["controller"].tolist()))
        err_cols = [c for c in self.metric_columns if c.startswith("max_abs_error_")]
        for name in names:
            rows = self.controller(name)
            ok = rows["status"] == "ok"
            worst = -1
            if (~ok).any():
                worst = int(rows["index"][~ok][0])
            elif ok.any():
                e = _np.max(_np.stack([rows[c] for c in err_cols]), axis=0)
                worst = int(rows["index"][int(_np.argmax(e))])
            out[name] = {
                "samples": int(ok.size),
                "ok": int(ok.sum()),
                "success_rate": float(ok.mean()) if ok.size else None,
                "metrics": {c: _stats(rows[c][ok]) for c in self.metric_columns},
                "worst_sample": {"index": worst},
            }
        return out

    def to_pandas(self) -> Any:
        """The samples as a pandas DataFrame (needs pandas)."""
        try:
            import pandas as pd  # type: ignore
        except ImportError as exc:  # pragma: no cover
            raise ImportError("MonteCarloResult.to_pandas needs pandas (Debian: python3-pandas)") from exc
        return pd.DataFrame({c: self.samples[c] for c in self.columns})

    def __repr__(self) -> str:
        state = "partial" if self.partial else "complete"
        return f"<contrail.MonteCarloResult: {self.completed} of {self.requested} samples ({state})>"


def montecarlo(
    scenario: ScenarioLike = None,
    samples: int = 100,
    seed: int = 1,
    threads: int = 1,
    *,
    distribution: str = "uniform",
    sigma_fraction: float = 0.25,
    q0_spread: Optional[Sequence[float]] = None,
    dq0_spread: Optional[Sequence[float]] = None,
    first: int = 0,
    count: Optional[int] = None,
    envelope: bool = True,
    progress: Union[bool, Callable[[Dict[str, Any]], None], None] = False,
) -> MonteCarloResult:
    """Monte Carlo over the declared uncertainty set, as ``contrail montecarlo``.

    ``samples`` plants are drawn (uniform, or ``"truncated_normal"`` with
    standard deviation ``sigma_fraction`` of each range), every controller runs
    on the same draws; sample k depends only on (seed, k), so the result does
    not depend on ``threads`` and equals the CLI's samples.csv. ``first`` and
    ``count`` run an index range. Memory stays flat: no trajectory is kept.
    Ctrl-C stops it (KeyboardInterrupt).
    """
    s = _scenario(scenario)
    q0 = _np.asarray(q0_spread, dtype=float) if q0_spread is not None else None
    dq0 = _np.asarray(dq0_spread, dtype=float) if dq0_spread is not None else None
    options = dict(samples=samples, seed=seed, threads=threads, distribution=distribution)
    raw = _call_with_progress(
        lambda cb: _contrail._montecarlo(
            s,
            int(samples),
            int(seed),
            int(threads),
            distribution,
            float(sigma_fraction),
            q0,
            dq0,
            int(first),
            -1 if count is None else int(count),
            bool(envelope),
            cb,
        ),
        progress,
    )
    return MonteCarloResult(raw, options)


# --- certify and rate --------------------------------------------------------------------------


def certify(
    scenario: ScenarioLike = None,
    *,
    out: Optional[Union[str, "_os.PathLike[str]"]] = None,
    samples: Optional[int] = None,
    seed: Optional[int] = None,
    find_region: bool = False,
    max_scale: float = 8.0,
    prove: bool = False,
    progress: Union[bool, Callable[[Dict[str, Any]], None], None] = False,
) -> Dict[str, Any]:
    """The contraction certificate of every controller, as ``contrail certify``.

    Returns certificate.json as a dict: per controller the rate along the run
    in a constant metric, the paper's condition (17) or (22) where it applies,
    and the sampled region check. ``find_region``: also the largest certified
    error-box scale (up to ``max_scale``); ``prove``: the interval proof over
    the region. With ``out``, writes the CLI's folder (certificate.json and
    figures). NaN and infinities are None.
    """
    s = _scenario(scenario)
    text = _call_with_progress(
        lambda cb: _contrail._certify(
            s,
            _os.fspath(out) if out is not None else "",
            samples,
            seed,
            bool(find_region),
            float(max_scale),
            bool(prove),
            cb,
        ),
        progress,
    )
    return _json.loads(text)


def tune(
    scenario: ScenarioLike = None,
    *,
    controller: str = "",
    samples: int = 16,
    input_limit: Optional[Union[float, Iterable[float]]] = None,
    evaluations: int = 200,
    budget: Optional[float] = None,
    gains: Optional[Iterable[str]] = None,
    bounds: Optional[Mapping[str, Tuple[float, float]]] = None,
    weights: Optional[Iterable[float]] = None,
    seed: int = 1,
    threads: int = 0,
    starts: int = 3,
    out: Optional[Union[str, "_os.PathLike[str]"]] = None,
    figures: bool = True,
    progress: Union[bool, Callable[[Dict[str, Any]], None], None] = False,
) -> Dict[str, Any]:
    """Tunes one controller's gains, as ``contrail tune`` (docs/tuning.md).

    Minimises the worst case over ``samples`` plants drawn from the declared
    uncertainty set (seed ``seed``) of the steady-state RMS error, subject to
    every run finishing and every commanded |u_i| <= ``input_limit`` (one
    value: every input; default: plant.input_limits, else none). ``gains``
    selects keys (default: every tunable gain of the type), ``bounds`` maps a
    key (or ``"J[1]"``) to (lo, hi). Returns tune.json as a dict, plus
    ``"tuned_scenario"``: the tuned scenario, loaded. With ``out``, also
    writes the CLI's folder (tuned.yaml, tune.json, history.csv, figure).
    Deterministic for a seed whatever ``threads``, unless ``budget`` (seconds)
    ends the search.
    """
    s = _scenario(scenario)
    if input_limit is None:
        limits: List[float] = []
    elif isinstance(input_limit, (int, float)):
        limits = [float(input_limit)]
    else:
        limits = [float(v) for v in input_limit]
    text, tuned_yaml = _call_with_progress(
        lambda cb: _contrail._tune(
            s,
            controller,
            int(samples),
            int(seed),
            int(threads),
            limits,
            [float(w) for w in weights] if weights is not None else [],
            int(evaluations),
            float("inf") if budget is None else float(budget),
            int(starts),
            list(gains) if gains is not None else [],
            [f"{k}={float(lo)!r}:{float(hi)!r}" for k, (lo, hi) in (bounds or {}).items()],
            _os.fspath(out) if out is not None else "",
            bool(figures),
            cb,
        ),
        progress,
    )
    result: Dict[str, Any] = _json.loads(text)
    result["tuned_scenario"] = _contrail._load_string(tuned_yaml, s.source, [])
    return result


def sweep(
    scenario: ScenarioLike = None,
    *,
    grid: Mapping[str, Any],
    out: Union[str, "_os.PathLike[str]"],
    samples: int = 0,
    seed: int = 1,
    threads: int = 0,
    resume: bool = False,
    figures: bool = True,
    progress: Union[bool, Callable[[Dict[str, Any]], None], None] = False,
) -> Dict[str, Any]:
    """Every combination of a grid of settings, as ``contrail sweep`` (docs/sweep.md).

    ``grid`` maps a dotted key path to its values: a list (``[1, 2, 4]``; each
    value as --set reads it) or the CLI's text (``"1:16:5:log"``). Each point
    is one run of every controller, or with ``samples`` a Monte Carlo of that
    many plants (common random numbers across the points). Writes the CLI's
    folder ``out`` (sweep.csv, sweep.json, heat maps) and returns
    ``{"columns": [...], "rows": [{column: value}, ...], "summary": sweep.json}``
    with numbers as floats (None where empty). ``resume=True`` continues an
    unfinished sweep of ``out``.
    """
    s = _scenario(scenario)
    specs = []
    for key, values in grid.items():
        if isinstance(values, str):
            specs.append(f"{key}={values}")
        else:
            specs.append(f"{key}=[" + ", ".join(_override_value(v) for v in values) + "]")
    folder = _os.fspath(out)
    _call_with_progress(
        lambda cb: _contrail._sweep(s, specs, int(samples), int(seed), int(threads), folder, bool(resume),
                                    bool(figures), cb),
        progress,
    )
    import csv as _csv

    with open(_os.path.join(folder, "sweep.csv"), newline="") as f:
        reader = _csv.reader(f)
        columns = next(reader)
        rows = []
        for r in reader:
            row: Dict[str, Any] = {}
            for name, text in zip(columns, r):
                if text == "":
                    row[name] = None
                    continue
                try:
                    row[name] = float(text)
                except ValueError:
                    row[name] = text
            rows.append(row)
    with open(_os.path.join(folder, "sweep.json")) as f:
        summary = _json.load(f)
    return {"columns": columns, "rows": rows, "summary": summary}


def rate(
    scenario: ScenarioLike = None,
    *,
    tolerance: Optional[float] = None,
    min_rate: float = 1.0,
    max_rate: float = 1.0e5,
    relative_tol: float = 0.01,
    progress: Union[bool, Callable[[Dict[str, Any]], None], None] = False,
) -> Dict[str, Dict[str, Any]]:
    """The slowest sampling rate [Hz] at which each controller still tracks, as ``contrail rate``.

    Bisection on log(rate) between ``min_rate`` and ``max_rate`` until
    hi/lo - 1 < ``relative_tol``; a rate passes when the sampled loop finishes
    and its steady-state max |e_i| stays within ``tolerance`` (default: twice
    the continuous loop's). Returns {controller: {found, rate, failing_rate,
    tolerance, continuous_error, evaluations, failure}}.
    """
    s = _scenario(scenario)
    tol = float("nan") if tolerance is None else float(tolerance)
    return _call_with_progress(
        lambda cb: _contrail._rate(s, tol, float(min_rate), float(max_rate), float(relative_tol), cb), progress
    )
