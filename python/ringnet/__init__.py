"""ringnet: the DEM engine for flexible rockfall barriers, from Python.

The same core and host crates as the ``ringnet`` command (no second implementation): a
scenario loaded here, edited by its dotted keys and run gives the same bits, the same
``digest`` and the same files as ``ringnet run``.

    import ringnet
    sc = ringnet.load_scenario("examples/scenarios/rockfall_test2.toml")
    sc["model.boulder.diameter_m"] = 0.5        # checked at once: ValueError if invalid
    r = ringnet.run(sc, out="out/d500")
    r.summary["peak_impact_force_n"], r.digest
    r.timeseries.plot(x="time_s", y="impact_force_n")

Runs release the GIL; Ctrl-C stops a run cleanly (what it has is written, marked
incomplete) and raises ``KeyboardInterrupt``.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path
from typing import Dict, Optional, Union

import numpy as np
import pandas as pd

from . import _ringnet
from ._ringnet import Scenario, parse_scenario

__all__ = [
    "Scenario",
    "Run",
    "load_scenario",
    "parse_scenario",
    "run",
    "decode",
    "decode_report",
    "sweep",
    "__version__",
]

__version__ = _ringnet.version()

PathLike = Union[str, "os.PathLike[str]"]


def load_scenario(path: PathLike) -> Scenario:
    """Load and check a scenario file (TOML).

    Raises ``ValueError`` with the messages of ``ringnet check`` (file:line:column, key,
    value, allowed range) if the file has problems, ``OSError`` if it cannot be read.
    """
    return _ringnet.load_scenario(os.fspath(path))


def _read_csv_dir(folder: Path) -> Dict[str, pd.DataFrame]:
    if not folder.is_dir():
        return {}
    return {p.stem: pd.read_csv(p) for p in sorted(folder.glob("*.csv"))}


class Run:
    """What a run gave: its summary, tables and instrument streams.

    Attributes:
        summary: ``summary.json`` as a dict.
        digest: the run's state digest (hex text, as in ``summary.json``).
        complete: False if the run was interrupted.
        timeseries: the ``timeseries`` table (unit-suffixed columns), or None if the
            experiment writes none.
        tables: every table of the run by name (``timeseries``, ``force_displacement``, ...).
        streams: the instrument data by file stem (``TL01`` ... measured, decoded from the
            stream; ``transducer_1`` ... ground truth), one DataFrame each.
        out: the output folder, or None if the run was kept in memory only.
    """

    def __init__(self, summary: dict, complete: bool, tables: Dict[str, pd.DataFrame],
                 streams: Dict[str, pd.DataFrame], out: Optional[Path]):
        self.summary = summary
        self.complete = complete
        self.tables = tables
        self.streams = streams
        self.out = out

    @property
    def digest(self) -> str:
        return self.summary["digest"]

    @property
    def timeseries(self) -> Optional[pd.DataFrame]:
        return self.tables.get("timeseries")

    def __repr__(self) -> str:
        state = "complete" if self.complete else "INCOMPLETE"
        return (f"Run({self.summary.get('scenario')!r}, digest={self.digest}, {state}, "
                f"tables={sorted(self.tables)}, streams={len(self.streams)})")


def _frame(columns, arrays) -> pd.DataFrame:
    # The arrays are the extension's own vectors; pandas keeps them without a copy where
    # it can (copy=False).
    return pd.DataFrame(dict(zip(columns, arrays)), copy=False)


def run(scenario: Union[Scenario, PathLike], out: Optional[PathLike] = None, threads: int = 1,
        progress: bool = True, force: bool = False) -> Run:
    """Run a scenario (a ``Scenario`` or a file path), as ``ringnet run``.

    With ``out`` the outputs are written there (refused if the folder is not empty, unless
    ``force``); without it they go to a temporary folder that is removed once read.
    ``threads`` steps the model on that many threads (the same bits for any number).
    """
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    keep = out is not None
    folder = Path(out) if keep else Path(tempfile.mkdtemp(prefix="ringnet-run-"))
    try:
        summary, complete, tables = _ringnet.run(scenario, os.fspath(folder), threads,
                                                 progress, force)
        frames = {name: _frame(cols, arrays) for name, cols, arrays in tables}
        streams = _read_csv_dir(folder / "streams")
    finally:
        if not keep:
            shutil.rmtree(folder, ignore_errors=True)
    return Run(json.loads(summary), complete, frames, streams, folder if keep else None)


def decode(path: PathLike, out: Optional[PathLike] = None) -> Dict[str, pd.DataFrame]:
    """Decode an instrument stream (``streams/instruments.bin``), as ``ringnet decode``.

    Returns one DataFrame per sensor, by sensor name, with the columns of the CSV files the
    command writes. Corrupted frames are skipped (never an exception for garbage); check
    ``decode_report(path)`` for what was lost. With ``out`` the CSV files are kept there.
    """
    keep = out is not None
    folder = Path(out) if keep else Path(tempfile.mkdtemp(prefix="ringnet-decode-"))
    try:
        _, _, sensors = _ringnet.decode(os.fspath(path), os.fspath(folder))
        return {name: pd.read_csv(csv) for _, name, csv in sensors}
    finally:
        if not keep:
            shutil.rmtree(folder, ignore_errors=True)


def decode_report(path: PathLike) -> str:
    """The decoder's report on a stream: frames, bad frames, sensors, completeness."""
    folder = Path(tempfile.mkdtemp(prefix="ringnet-decode-"))
    try:
        report, _, _ = _ringnet.decode(os.fspath(path), os.fspath(folder))
        return report
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def sweep(path: PathLike, out: PathLike, threads: Optional[int] = None, progress: bool = True,
          force: bool = False) -> pd.DataFrame:
    """Run a sweep file into ``out``, as ``ringnet sweep``; returns ``sweep.csv``.

    Run again into the same folder, an interrupted sweep resumes without rerunning its
    finished runs. ``threads`` is the number of runs at once (default: one per core).
    """
    complete, failed, resumed, csv = _ringnet.run_sweep(os.fspath(path), os.fspath(out),
                                                       threads or 0, progress, force)
    return pd.read_csv(csv, dtype={"digest": str})
