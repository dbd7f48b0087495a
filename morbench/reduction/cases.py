"""The benchmark cases: plants, reduction orders, bands, thesis settings, published models.

A case is one TOML file.  The built-in cases live in the top-level ``cases/`` folder (installed
as the package ``morbench_cases``); more folders can be added with the environment variable
``MORBENCH_CASES`` (paths separated by ``os.pathsep``).  Adding a case is adding a file::

    name = "H7"                 # unique name
    title = "..."
    source = "where it is published"
    order = 3                   # reduction order r
    response = "step"           # or "impulse": the time response scored by SER_t (eq. 3.1)
    horizon = 5.0               # T_s in seconds
    default_band = "low"        # a band name below
    default_plant = "printed"   # a key of [plants.*]
    [plants.printed]            # any spec accepted by morbench.core.systems.tf_from_spec
    num = [...]
    den = [...]
    [awls.low]                  # optional AWLS/MFT settings; each adds a band [w0, wB]
    fs = 64.0                   #   sampling frequency, Hz
    n_samples = 1024            #   data length N; w0 = 2*pi*fs/N
    wb_over_pi = 10.0           #   modulating bandwidth wB / pi
    [bands]
    full = [0.1, 1e4]           # more named bands, rad/s
    [mffm]                      # optional settings of one method (any table name)
    fs = 200.0
    [[published]]               # published reduced models (reference rows)
    name = "BR"
    eq = "3.5"
    num = [...]
    den = [...]
"""

from __future__ import annotations

import math
import os
import tomllib
from collections.abc import Iterator
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

import control as ct

from morbench.core.bands import Band, parse_band
from morbench.core.errors import MorbenchError, UnknownNameError
from morbench.core.recordgrid import RecordGrid
from morbench.core.systems import check_plant, tf_from_spec

__all__ = ["Case", "PublishedModel", "RecordSettings", "get", "names", "all_cases"]


@dataclass(frozen=True)
class RecordSettings(RecordGrid):
    """The record a case prescribes for one band (the thesis' ``[awls.<band>]`` tables, Shen
    §3.2): sampling frequency Fs (Hz), length N, modulating bandwidth wB (rad/s), numerator
    degree; w0 = 2 pi Fs / N and M = floor(wB / w0) derived.  Plain data: the methods that
    use it (awls, wls, ls, mffm) turn it into their own settings."""

    fs: float
    n_samples: int
    wb: float
    num_degree: int | None = None
    origin: str = "explicit"
    name: str = ""
    eq: str = ""


@dataclass(frozen=True)
class PublishedModel:
    """A reduced model printed in the source, kept with its equation number."""

    name: str
    eq: str
    method: str
    spec: dict[str, Any]
    band: str | None = None
    note: str = ""
    printed_spec: dict[str, Any] | None = None

    @property
    def system(self) -> ct.TransferFunction:
        return tf_from_spec(self.spec)

    @property
    def printed_system(self) -> ct.TransferFunction:
        """The digits exactly as printed (differs from :attr:`system` only for OCR slips)."""
        return tf_from_spec(self.printed_spec or self.spec)


@dataclass(frozen=True)
class Case:
    """One benchmark plant with everything needed to reduce and score it."""

    name: str
    title: str
    source: str
    order: int
    response: str
    horizon: float
    default_band: str
    default_plant: str
    plants: dict[str, ct.TransferFunction]
    plant_notes: dict[str, str]
    awls: dict[str, RecordSettings]
    bands: dict[str, tuple[float, float]]
    published: dict[str, PublishedModel]
    path: Path | None = field(default=None, compare=False)
    #: per-method settings tables of the case file, e.g. ``[mffm]`` -> {"fs": 200.0, ...}
    method_settings: dict[str, dict[str, Any]] = field(default_factory=dict, compare=False)

    @property
    def plant(self) -> ct.TransferFunction:
        """The plant the source actually used (``default_plant``)."""
        return self.plants[self.default_plant]

    @property
    def plant_order(self) -> int:
        return len(self.plant.den[0][0]) - 1

    @property
    def band_names(self) -> list[str]:
        return list(self.bands)

    def band(self, spec: str | Band | None = None) -> Band:
        """Resolve a band name or ``W1:W2`` for this case
        (:func:`morbench.core.bands.parse_band`)."""
        return parse_band(spec, self)

    def model(self, name: str) -> PublishedModel:
        try:
            return self.published[name]
        except KeyError:
            raise UnknownNameError(
                f"case {self.name} has no published model '{name}'; "
                f"its models are {', '.join(self.published)}"
            ) from None

    def settings_table(self, key: str, band: str | None = None) -> Any:
        """The case file's settings for one method, or None: ``"awls"`` gives the
        :class:`RecordSettings` of ``band`` (when it is one of the ``[awls.*]`` bands), any
        other ``key`` a copy of the table ``[key]`` (e.g. ``[mffm]``)."""
        if key == "awls":
            return self.awls.get(band) if band is not None else None
        table = self.method_settings.get(key)
        return dict(table) if table is not None else None

    def awls_settings(self, band: str | None = None) -> RecordSettings | None:
        """The AWLS settings of a named band (default band when None), or None."""
        key = self.default_band if band in (None, "default") else band
        return self.awls.get(key)


_KNOWN_TABLES = {"plants", "awls", "bands"}


def require_key(data: dict[str, Any], key: str, path: Path) -> Any:
    """``data[key]`` of the case file ``path``, refused in one line when it is absent."""
    if key not in data:
        raise MorbenchError(f"case file {path} lacks '{key}'")
    return data[key]


def read_case_toml(path: Path) -> dict[str, Any]:
    """The parsed TOML of the case file ``path``, refused in one line when it is not TOML."""
    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as e:
        raise MorbenchError(f"case file {path} is not valid TOML: {e}") from None


def load_case(path: str | Path) -> Case:
    """Read and validate one case file."""
    path = Path(path)
    data = read_case_toml(path)
    name = str(require_key(data, "name", path))
    plants_raw = require_key(data, "plants", path)
    plants = {k: tf_from_spec(v) for k, v in plants_raw.items()}
    for p in plants.values():
        check_plant(p)
    default_plant = str(data.get("default_plant", next(iter(plants))))
    if default_plant not in plants:
        raise MorbenchError(f"case {name}: default_plant '{default_plant}' is not in [plants]")
    awls = {
        k: RecordSettings(
            name=k,
            fs=float(v["fs"]),
            n_samples=int(v["n_samples"]),
            wb=float(v["wb_over_pi"]) * math.pi if "wb_over_pi" in v else float(v["wb"]),
            num_degree=v.get("num_degree"),
            origin=f"thesis ({v.get('eq', '')})",
            eq=str(v.get("eq", "")),
        )
        for k, v in data.get("awls", {}).items()
    }
    bands: dict[str, tuple[float, float]] = {k: (s.w0, s.wb) for k, s in awls.items()}
    for k, v in data.get("bands", {}).items():
        bands[k] = (float(v[0]), float(v[1]))
        Band(*bands[k], k)  # validates
    default_band = str(data.get("default_band", next(iter(bands), "")))
    if default_band not in bands:
        raise MorbenchError(f"case {name}: default_band '{default_band}' is not a band")
    published = {}
    for row in data.get("published", []):
        spec = {k: v for k, v in row.items() if k not in ("printed_num", "printed_den")}
        printed = None
        if "printed_num" in row or "printed_den" in row:
            printed = dict(spec)
            printed["num"] = row.get("printed_num", spec.get("num"))
            printed["den"] = row.get("printed_den", spec.get("den"))
        published[row["name"]] = PublishedModel(
            name=row["name"],
            eq=str(row.get("eq", "")),
            method=str(row.get("method", "")),
            spec=spec,
            band=row.get("band"),
            note=str(row.get("note", "")).strip(),
            printed_spec=printed,
        )
    response = str(data.get("response", "step"))
    if response not in ("step", "impulse"):
        raise MorbenchError(f"case {name}: response must be 'step' or 'impulse'")
    return Case(
        name=name,
        title=str(data.get("title", name)),
        source=str(data.get("source", "")),
        order=int(require_key(data, "order", path)),
        response=response,
        horizon=float(require_key(data, "horizon", path)),
        default_band=default_band,
        default_plant=default_plant,
        plants=plants,
        plant_notes={k: str(v.get("note", "")) for k, v in plants_raw.items()},
        awls=awls,
        bands=bands,
        published=published,
        path=path,
        method_settings={k: dict(v) for k, v in data.items()
                         if isinstance(v, dict) and k not in _KNOWN_TABLES},
    )


def _case_dirs() -> list[Path]:
    """The built-in case folder, then every entry of ``MORBENCH_CASES``.

    Empty entries (a trailing ``os.pathsep``) are skipped; an entry that is not an existing
    folder is refused rather than silently ignored, so a typo does not hide its cases.
    """
    dirs = [Path(str(resources.files("morbench_cases")))]
    extra = os.environ.get("MORBENCH_CASES", "")
    for p in extra.split(os.pathsep):
        if not p:
            continue
        d = Path(p)
        if not d.is_dir():
            what = "does not exist" if not d.exists() else "is not a directory"
            raise MorbenchError(
                f"MORBENCH_CASES entry '{p}' {what}; fix the path or unset MORBENCH_CASES"
            )
        dirs.append(d)
    return dirs


def _case_files() -> Iterator[Path]:
    for d in _case_dirs():
        if d.is_dir():
            yield from sorted(d.glob("*.toml"))


@cache
def _load_all(dirs_key: tuple[str, ...]) -> dict[str, Case]:
    out: dict[str, Case] = {}
    for f in _case_files():
        c = load_case(f)
        out[c.name] = c
    return out


def all_cases() -> dict[str, Case]:
    """Every case, keyed by name, in file order."""
    return _load_all(tuple(str(d) for d in _case_dirs()))


def names() -> list[str]:
    return list(all_cases())


def get(name: str, plant: str | None = None) -> Case:
    """Look a case up by name (case-insensitive), e.g. ``morbench.cases.get("H2")``.

    Parameters
    ----------
    name : str
        Case name.
    plant : str, optional
        Which plant variant becomes ``case.plant`` (e.g. ``"printed"`` for H1 as printed).
    """
    cases = all_cases()
    match = next((c for k, c in cases.items() if k.lower() == str(name).lower()), None)
    if match is None:
        raise UnknownNameError(f"unknown case '{name}'; the cases are {', '.join(cases)}")
    if plant is not None and plant != match.default_plant:
        if plant not in match.plants:
            raise UnknownNameError(
                f"case {match.name} has no plant '{plant}'; "
                f"its plants are {', '.join(match.plants)}"
            )
        from dataclasses import replace

        match = replace(match, default_plant=plant)
    return match
