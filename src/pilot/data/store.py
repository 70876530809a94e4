"""The demonstration store: a zarr (v3) directory of time-concatenated arrays.

Layout (that of diffusion_policy's ReplayBuffer)::

    zarr.json            group attributes: format, schema_version, the collection config,
                         the commit record, per-platform bounds, normalisation statistics
    data/<name>          one array per entry of pilot.data.schema.STEP_ARRAYS, axis 0 = step
    meta/episode_ends    int64[E] exclusive end step of each episode
    meta/episode_seed    int64[E] the episode's seed (arena and sensor noise)
    meta/episode_outcome uint8[E] index into pilot.data.schema.OUTCOMES

Chunks are Blosc-zstd compressed (bit-shuffled) with a CRC-32C checksum, so a truncated
or corrupted chunk fails loudly on read instead of decoding to garbage.

**Commit protocol.** An episode's arrays are appended first (every chunk file is written
atomically by zarr, a temporary file and a rename), then the group attributes — one
atomic file — record the new episode and step counts. Readers only see committed
episodes; a writer that reopens a store truncates whatever lies beyond the commit record
(and zeroes it inside the last chunk, so the bytes equal those of an uninterrupted run).

**Validation.** Every read names the store and the array it is about: a missing array, one
of the wrong dtype or number of axes, one shorter than the commit record, a missing or
corrupt chunk, a NaN or an infinity in a floating-point array (with its step and episode)
and ``episode_ends`` that do not rise strictly from > 0 to the committed step count are
each one :class:`DatasetError` line, never a ``KeyError`` or silent garbage. An episode is
checked before any of its bytes are written (:meth:`DemoStore.append`): a non-finite or
ill-shaped one is refused and the store keeps what it had committed. :meth:`DemoStore.check`
is the whole verification and :meth:`DemoStore.verify` the one guard every command that
consumes a store runs before it reads or extends one: ``pilot dataset check``, ``pilot
collect`` (:meth:`DemoStore.resume`), ``pilot train`` and ``pilot dagger``
(:class:`pilot.data.dataset.DemoDataset`). It reads every committed chunk (about 1 s per
30 MB here), so a store whose data disagree with its statistics is refused by all of them.
"""

from __future__ import annotations

import json
import math
import shutil
import tempfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pilot.data.schema import OUTCOMES, STEP_ARRAYS, STEP_ROWS, Demonstration
from pilot.errors import ConfigError, DatasetError
from pilot.schema import check_document, integer, mapping, number, text
from pilot.validation import check_format

FORMAT = "pilot-demonstrations"
SCHEMA_VERSION = 1
META_ARRAYS = {"episode_ends": "int64", "episode_seed": "int64", "episode_outcome": "uint8"}
#: arrays whose mean and std are kept as normalisation statistics
STATS_ARRAYS = ("velocity_h", "goal_h", "control_points_h", "accel_cmd_h")
STEP_CHUNK_BYTES = 4 << 20  # about 4 MiB of raw data per chunk
META_CHUNK = 4096
#: relative tolerance of the normalisation sums recomputed by a full check (float64 sums
#: of float32 values in another order differ by ~1e-12; a tampered array by far more)
STATS_RTOL = 1e-6
# where a size named in STEP_ROWS is fixed by the collection config
_CONFIG_SIZES = {"h": ("episode", "depth_height"), "w": ("episode", "depth_width"),
                 "M": ("episode", "segments"), "K": ("slots",)}


def _codecs():
    from zarr.codecs import BloscCodec, Crc32cCodec

    return [BloscCodec(cname="zstd", clevel=3, shuffle="bitshuffle"), Crc32cCodec()]


def _steps_per_chunk(row_shape: tuple[int, ...], dtype: str) -> int:
    row_bytes = int(np.prod(row_shape, dtype=np.int64)) * np.dtype(dtype).itemsize
    return max(64, min(4096, STEP_CHUNK_BYTES // max(row_bytes, 1)))


def _one_line(err: BaseException) -> str:
    return " ".join(str(err).split())


def _is_count(value: Any) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def _numbers(value: Any) -> np.ndarray | None:
    """float64[N] of a non-empty JSON list of finite numbers, else None."""
    if (not isinstance(value, list) or not value
            or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in value)):
        return None
    array = np.asarray(value, dtype=np.float64)
    return array if np.all(np.isfinite(array)) else None


def _short(values: Any, limit: int = 5) -> str:
    values = list(values)
    return str(values[:limit])[:-1] + (", …]" if len(values) > limit else "]")


def _num(value: Any) -> str:
    """A float32 or float64 value as a short decimal (0.05, not 0.05000000074505806)."""
    return f"{float(value):.7g}"


def _key(name: str) -> str:
    return f"meta/{name}" if name in META_ARRAYS else f"data/{name}"


#: the platforms a store is flown on (pilot.world.PLATFORMS, which this layer does not import)
STORE_PLATFORMS = ("quadrotor", "fixedwing")
#: what a store's ``config`` attribute (the collection's settings) must hold
STORE_CONFIG = {
    "platform": text(), "seed": integer(ge=0), "arena": text(required=False),
    "planner": text(required=False), "planner_options": mapping(required=False),
    "slots": integer(ge=1, le=256, required=False),
    "perturb_mps": number(ge=0, le=20, required=False),
    "episode": mapping({"vehicle": mapping(required=False),
                        "planning_hz": integer(ge=1, le=200, required=False),
                        "degree": integer(ge=2, required=False),
                        "segments": integer(ge=1, required=False)}, required=False),
}


def _config_problem(config: dict[str, Any]) -> str | None:
    """What is wrong with the ``config`` attribute's fields (None: it is sound)."""
    try:
        check_document(config, STORE_CONFIG, "zarr.json attribute config", DatasetError)
    except DatasetError as err:
        return str(err)
    if config["platform"] not in STORE_PLATFORMS:
        return (f"zarr.json attribute config: platform {config['platform']!r} is not one of "
                f"{', '.join(STORE_PLATFORMS)}")
    return None


def _bounds_problem(bounds: Any) -> str | None:
    """What is wrong with the ``bounds`` attribute (None: it is sound)."""
    if not isinstance(bounds, dict):
        return "zarr.json attribute 'bounds' is missing or not a mapping"
    lengths = []
    for name in ("velocity", "acceleration"):
        if _numbers(bounds.get(name)) is None:
            return (f"zarr.json attribute bounds.{name} is not a list of finite numbers "
                    f"({bounds.get(name)!r:.80})")
        lengths.append(len(bounds[name]))
    if lengths[0] != lengths[1]:
        return (f"zarr.json attributes bounds.velocity and bounds.acceleration have "
                f"{lengths[0]} and {lengths[1]} facets")
    speed = bounds.get("min_speed")
    if (isinstance(speed, bool) or not isinstance(speed, (int, float))
            or not math.isfinite(speed) or speed < 0):
        return f"zarr.json attribute bounds.min_speed is not a finite number >= 0 ({speed!r})"
    return None


def _stats_problem(sums: Any) -> str | None:
    """What is wrong with the ``stats_sums`` attribute (None: it is sound)."""
    if not isinstance(sums, dict):
        return "zarr.json attribute 'stats_sums' is missing or not a mapping"
    for name in STATS_ARRAYS:
        s = sums.get(name)
        if not isinstance(s, dict):
            return f"zarr.json attribute stats_sums.{name} is missing"
        if not _is_count(s.get("count")):
            return (f"zarr.json attribute stats_sums.{name}.count is not a count "
                    f"({s.get('count')!r})")
        total, squares = _numbers(s.get("sum")), _numbers(s.get("sumsq"))
        if total is None or squares is None or len(total) != len(squares):
            return (f"zarr.json attribute stats_sums.{name} holds no finite sum and sumsq of "
                    f"equal length (the normalisation statistics)")
        if np.any(squares < 0):
            return f"zarr.json attribute stats_sums.{name}.sumsq is negative"
    return None


def episode_problem(demo: Demonstration, rows: dict[str, tuple] | None = None,
                    bounds: dict[str, Any] | None = None, seed: int | None = None) -> str | None:
    """What keeps ``demo`` out of a store (None: nothing): every array of
    :data:`STEP_ARRAYS` with one row per step (``rows``: the store's row shapes), of a finite
    value in its store dtype, a known outcome, finite bounds (equal to the store's
    ``bounds``), and the seed the store expects next (``seed``)."""
    who = f"episode seed {demo.seed}"
    if isinstance(demo.seed, bool) or not isinstance(demo.seed, (int, np.integer)):
        return f"{who}: the seed is not an integer"
    if seed is not None and int(demo.seed) != seed:
        return f"{who}: the store's next episode has seed {seed}"
    if demo.outcome not in OUTCOMES:
        return f"{who}: unknown outcome {demo.outcome!r} (one of {', '.join(OUTCOMES)})"
    missing = [name for name in STEP_ARRAYS if name not in demo.steps]
    if missing:
        return f"{who} has no array {missing[0]}"
    length = len(demo.steps["time_s"])
    if length == 0:
        return f"{who} has no steps"
    for name, (dtype, _) in STEP_ARRAYS.items():
        values = np.asarray(demo.steps[name])
        if values.ndim != 1 + len(STEP_ROWS[name]) or len(values) != length:
            return (f"{who}: {name} has shape {values.shape}, expected {length} steps of "
                    f"{STEP_ROWS[name]}")
        if rows is not None and values.shape[1:] != rows[name]:
            return f"{who}: {name} rows are {values.shape[1:]}, the store's are {rows[name]}"
        if values.dtype.kind not in "biuf":
            return f"{who}: {name} is {values.dtype}, not numbers"
        with np.errstate(over="ignore", invalid="ignore"):
            stored = values.astype(dtype)
        if values.dtype.kind == "f" or stored.dtype.kind == "f":
            finite = np.isfinite(values) & np.isfinite(stored)
            if not np.all(finite):
                step = int(np.flatnonzero(~finite.reshape(length, -1).all(axis=1))[0])
                bad = values[step][~finite[step]] if values.ndim > 1 else values[step]
                value = np.asarray(bad).reshape(-1)[0]
                return f"{who}: {name} is not finite at step {step} ({_num(value)} as {dtype})"
        if stored.dtype.kind != "f":
            with np.errstate(invalid="ignore"):
                exact = np.asarray(stored.astype(values.dtype) == values)
            if not np.all(exact):
                step = int(np.flatnonzero(~exact.reshape(length, -1).all(axis=1))[0])
                return f"{who}: {name} does not fit {dtype} at step {step}"
    for name in ("velocity_bound", "acceleration_bound"):
        if _numbers(np.asarray(getattr(demo, name), dtype=float).tolist()) is None:
            return f"{who}: {name} is not finite ({getattr(demo, name)!r:.80})"
    if not (isinstance(demo.min_speed, (int, float, np.number)) and math.isfinite(demo.min_speed)
            and demo.min_speed >= 0):
        return f"{who}: min_speed is not a finite number >= 0 ({demo.min_speed!r})"
    if bounds is not None:
        mine = {"velocity": demo.velocity_bound, "acceleration": demo.acceleration_bound,
                "min_speed": demo.min_speed}
        for name, value in mine.items():
            value = np.asarray(value, dtype=float)
            theirs = np.asarray(bounds[name], dtype=float)
            if value.shape != theirs.shape or not np.allclose(value, theirs, rtol=1e-9,
                                                              atol=1e-12):
                return (f"{who}: its {name} bounds differ from the store's (one set of "
                        f"bounds per store)")
    return None


@dataclass(frozen=True)
class Committed:
    episodes: int
    steps: int


class DemoStore:
    """Open a store for reading (``DemoStore(path)``), or for writing: :meth:`resume` an
    existing one or :meth:`create` a new one."""

    def __init__(self, path: str | Path, mode: str = "r") -> None:
        import zarr

        self.path = Path(path)
        if not self.path.exists():
            raise DatasetError(f"{self.path}: no such dataset (make one with pilot collect)")
        if not self.path.is_dir():
            raise DatasetError(f"{self.path}: not a pilot dataset (a file, not a store "
                               f"directory)")
        if not (self.path / "zarr.json").is_file():
            raise DatasetError(f"{self.path}: not a pilot dataset (no zarr.json)")
        try:
            self.root = zarr.open_group(self.path, mode=mode)
            attrs = dict(self.root.attrs)
        except Exception as err:  # zarr raises many kinds on a broken store
            raise DatasetError(f"{self.path}: not a readable zarr store "
                               f"({_one_line(err)})") from None
        check_format(self.path, attrs, FORMAT, SCHEMA_VERSION, "pilot dataset", DatasetError)
        self.attrs = attrs
        record = attrs.get("committed")
        if not (isinstance(record, dict) and _is_count(record.get("episodes"))
                and _is_count(record.get("steps"))
                and (record["episodes"] == 0) == (record["steps"] == 0)
                and record["steps"] >= record["episodes"]):
            raise DatasetError(f"{self.path}: the commit record (zarr.json attribute "
                               f"'committed') is malformed: {record!r:.100}")
        self.committed = Committed(int(record["episodes"]), int(record["steps"]))
        self._ends: np.ndarray | None = None

    # --- reading ---------------------------------------------------------------------
    @property
    def config(self) -> dict[str, Any]:
        config = self.attrs.get("config")
        if not isinstance(config, dict):
            raise DatasetError(f"{self.path}: zarr.json holds no collection config "
                               f"(attribute 'config')")
        return config

    @property
    def bounds(self) -> dict[str, Any]:
        """The velocity and acceleration facets' right-hand sides (float64[F]) and the
        minimum speed (m/s), checked finite."""
        problem = _bounds_problem(self.attrs.get("bounds"))
        if problem:
            raise DatasetError(f"{self.path}: {problem}")
        b = self.attrs["bounds"]
        return {"velocity": np.asarray(b["velocity"], dtype=np.float64),
                "acceleration": np.asarray(b["acceleration"], dtype=np.float64),
                "min_speed": float(b["min_speed"])}

    def array(self, name: str):
        """The zarr array ``name`` (``meta/`` or ``data/``), its dtype, axes and chunking
        checked; :class:`DatasetError` naming it when it is missing or not what a pilot
        dataset holds."""
        import zarr

        if name in META_ARRAYS:
            dtype, ndim = META_ARRAYS[name], 1
        elif name in STEP_ARRAYS:
            dtype, ndim = STEP_ARRAYS[name][0], 1 + len(STEP_ROWS[name])
        else:
            raise DatasetError(f"{self.path}: a pilot dataset has no array {name!r}")
        key = _key(name)
        try:
            with zarr.config.set({"array.write_empty_chunks": True}):  # every chunk on disk
                array = self.root[key]
        except KeyError:
            raise DatasetError(f"{self.path}: array {key} is missing") from None
        except Exception as err:
            raise DatasetError(f"{self.path}: array {key} is unreadable "
                               f"({_one_line(err)})") from None
        if not isinstance(array, zarr.Array):
            raise DatasetError(f"{self.path}: {key} is not an array")
        if array.dtype != np.dtype(dtype):
            raise DatasetError(f"{self.path}: array {key} is {array.dtype}; a pilot dataset "
                               f"stores it as {dtype}")
        if array.ndim != ndim:
            raise DatasetError(f"{self.path}: array {key} has shape {array.shape}; a pilot "
                               f"dataset stores it with {ndim} axes")
        if tuple(array.chunks[1:]) != tuple(array.shape[1:]):
            raise DatasetError(f"{self.path}: array {key} is chunked across its rows "
                               f"(chunks {array.chunks}, shape {array.shape})")
        return array

    def _length(self, name: str) -> int:
        return self.committed.episodes if name in META_ARRAYS else self.committed.steps

    def _checked_array(self, name: str):
        array = self.array(name)
        need = self._length(name)
        if array.shape[0] < need:
            raise DatasetError(f"{self.path}: array {_key(name)} has {array.shape[0]} rows, the "
                               f"commit record needs {need}")
        return array

    def _chunks(self, array, name: str, first: int = 0) -> Iterator[tuple[int, np.ndarray]]:
        """(start step, values) of each committed chunk from index ``first`` on, each one
        present, checksummed and (floating point) finite, else :class:`DatasetError`."""
        length = self._length(name)
        step = array.chunks[0]
        for index in range(first, -(-length // step)):
            start, stop = index * step, min((index + 1) * step, length)
            key = self._chunk_file(array, index)
            if not key.is_file():
                raise DatasetError(f"{self.path}: chunk {key.relative_to(self.path)} is missing")
            try:
                values = array[start:stop]
            except Exception as err:
                raise DatasetError(f"{self.path}: chunk {key.relative_to(self.path)} is "
                                   f"corrupt ({_one_line(err)})") from None
            if values.dtype.kind == "f":
                finite = np.isfinite(values).reshape(len(values), -1)
                if not finite.all():
                    row = int(np.flatnonzero(~finite.all(axis=1))[0])
                    value = values[row].reshape(-1)[~finite[row]][0]
                    raise DatasetError(f"{self.path}: array {_key(name)} is not finite at "
                                       f"{self._where(start + row)} ({_num(value)})")
            yield start, values

    def _where(self, step: int) -> str:
        """``step S (episode E, its step s)``, the episode left out when the episode
        boundaries cannot be read."""
        if self._ends is None:
            try:
                self.episode_ends()
            except DatasetError:
                return f"step {step}"
        episode = int(np.searchsorted(self._ends, step, side="right"))
        first = int(self._ends[episode - 1]) if episode else 0
        return f"step {step} (episode {episode}, its step {step - first})"

    def read(self, name: str) -> np.ndarray:
        """The committed part of one array, read chunk by chunk; a missing array, a chunk that
        is missing or fails its checksum, or a non-finite value raises
        :class:`DatasetError` naming the store and the array (the step, for a value)."""
        array = self._checked_array(name)
        out = np.empty((self._length(name), *array.shape[1:]), dtype=array.dtype)
        for start, values in self._chunks(array, name):
            out[start:start + len(values)] = values
        return out

    def _chunk_file(self, array, index: int) -> Path:
        key = array.metadata.encode_chunk_key((index,) + (0,) * (array.ndim - 1))
        return self.path / array.path / key

    def _ends_problem(self, ends: np.ndarray) -> str | None:
        T = self.committed.steps
        if not len(ends):
            return None
        if ends[0] <= 0:
            return f"meta/episode_ends: episode 0 ends at step {ends[0]} (an episode has steps)"
        rises = np.diff(ends) > 0
        if not rises.all():
            e = int(np.flatnonzero(~rises)[0]) + 1
            return (f"meta/episode_ends is not strictly increasing: episode {e} ends at step "
                    f"{ends[e]}, episode {e - 1} at {ends[e - 1]}")
        if ends[-1] != T:
            return (f"meta/episode_ends: the last episode ends at step {ends[-1]}, the commit "
                    f"record holds {T} steps")
        return None

    def episode_ends(self) -> np.ndarray:
        """int64[E] exclusive end step of each committed episode, checked to rise strictly
        from > 0 to the committed step count."""
        if self._ends is None:
            ends = self.read("episode_ends")
            problem = self._ends_problem(ends)
            if problem:
                raise DatasetError(f"{self.path}: {problem}")
            self._ends = ends
        return self._ends.copy()

    def stats(self) -> dict[str, dict[str, list]]:
        """Per-component mean and std of :data:`STATS_ARRAYS` over the committed steps."""
        problem = _stats_problem(self.attrs.get("stats_sums"))
        if problem:
            raise DatasetError(f"{self.path}: {problem}")
        out = {}
        for name in STATS_ARRAYS:
            s = self.attrs["stats_sums"][name]
            count = max(s["count"], 1)
            mean = np.asarray(s["sum"]) / count
            var = np.maximum(np.asarray(s["sumsq"]) / count - mean**2, 0.0)
            out[name] = {"mean": mean.tolist(), "std": np.sqrt(var).tolist()}
        return out

    def check(self, full: bool = True) -> list[str]:
        """Every problem found, one line each, without the store's path (empty: the store is
        sound).

        The cheap part (``full=False``; for a quick look, never before data is used): the
        attributes (the config, finite bounds and normalisation sums, their counts against
        the commit record), the data and meta groups' metadata, every array present with its
        dtype, axes and row shapes consistent with each other and the config, at least as
        long as the commit record,
        the meta arrays read (``episode_ends`` strictly increasing from > 0 to the committed
        steps, ``episode_outcome`` indexing :data:`OUTCOMES`, ``episode_seed`` = seed +
        episode), every committed chunk file present and the last committed chunk of each
        array read (the one the next append rewrites).

        ``full`` adds, chunk by chunk (memory bounded by one chunk of one array): every
        committed chunk read and checksummed, every floating-point value finite (the first
        bad one named by step and episode), ``time_s`` restarting at 0 with each episode and
        rising within it, and the normalisation sums recomputed.
        """
        problems: list[str] = []
        prefix = f"{self.path}: "

        def note(err: DatasetError) -> None:
            problems.append(str(err).removeprefix(prefix))

        for problem in (_bounds_problem(self.attrs.get("bounds")),
                        _stats_problem(self.attrs.get("stats_sums"))):
            if problem:
                problems.append(problem)
        try:
            config = self.config
        except DatasetError as err:
            note(err)
            config = {}
        if config and (problem := _config_problem(config)):
            problems.append(problem)
        arrays = {}
        for name in (*META_ARRAYS, *STEP_ARRAYS):
            try:
                arrays[name] = self._checked_array(name)
            except DatasetError as err:
                note(err)
        for group in ("data", "meta"):  # reads pass by them; other zarr readers do not
            if (self.path / group).is_dir() and not _is_group(self.path / group / "zarr.json"):
                problems.append(f"{group}/zarr.json is missing or not a zarr group's metadata")
        problems += self._shape_problems(arrays, config)
        meta = {}
        for name in META_ARRAYS:
            if name in arrays:
                try:
                    meta[name] = self.read(name)
                except DatasetError as err:
                    note(err)
        ends = meta.get("episode_ends")
        if ends is not None:
            problem = self._ends_problem(ends)
            if problem:
                problems.append(problem)
                ends = None
            else:
                self._ends = ends
        outcome = meta.get("episode_outcome")
        if outcome is not None and np.any(outcome >= len(OUTCOMES)):
            e = int(np.flatnonzero(outcome >= len(OUTCOMES))[0])
            problems.append(f"meta/episode_outcome of episode {e} is {outcome[e]}, not an index "
                            f"into the {len(OUTCOMES)} outcomes {OUTCOMES}")
        seeds, first_seed = meta.get("episode_seed"), config.get("seed")
        if seeds is not None and _is_count(first_seed):
            expected = first_seed + np.arange(len(seeds))
            if not np.array_equal(seeds, expected):
                e = int(np.flatnonzero(seeds != expected)[0])
                problems.append(f"meta/episode_seed of episode {e} is {seeds[e]}, the config's "
                                f"seed {first_seed} + {e} is {expected[e]}")
        sums = {}
        for name in STEP_ARRAYS:
            if name not in arrays:
                continue
            try:
                if full:
                    sums[name] = self._scan(name, arrays[name], ends)
                else:
                    self._spot_check(name, arrays[name])
            except DatasetError as err:
                note(err)
        problems += self._stats_problems(arrays, sums)
        return problems

    def verify(self, full: bool = True) -> None:
        """:meth:`check` (in full unless ``full`` is False), raising its first problem as one
        :class:`DatasetError` line: the guard every consumer of a store runs."""
        problems = self.check(full)
        if problems:
            more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
            raise DatasetError(f"{self.path}: {problems[0]}{more}")

    def _shape_problems(self, arrays: dict, config: dict) -> list[str]:
        """Row shapes against :data:`STEP_ROWS`: fixed sizes, sizes shared by name, sizes the
        config fixes (h, w, M, m + 1, K) and F against the bounds."""
        sizes: dict[str, tuple[int, str]] = {}
        for symbol, path in _CONFIG_SIZES.items():
            value: Any = config
            for part in path:
                value = value.get(part) if isinstance(value, dict) else None
            if _is_count(value):
                sizes[symbol] = (value, f"the config's {'.'.join(path)}")
        degree = (config.get("episode") or {}).get("degree") if isinstance(
            config.get("episode"), dict) else None
        if _is_count(degree):
            sizes["m+1"] = (degree + 1, "the config's episode.degree + 1")
        if _bounds_problem(self.attrs.get("bounds")) is None:
            sizes["F"] = (len(self.attrs["bounds"]["velocity"]), "bounds.velocity")
        problems = []
        for name, array in arrays.items():
            if name not in STEP_ROWS:
                continue
            row = tuple(array.shape[1:])
            for symbol, size in zip(STEP_ROWS[name], row, strict=True):
                if isinstance(symbol, int):
                    if size != symbol:
                        problems.append(f"array data/{name} has rows {row}, a pilot dataset "
                                        f"has {STEP_ROWS[name]}")
                        break
                    continue
                known = sizes.setdefault(symbol, (size, f"data/{name}"))
                if known[0] != size:
                    problems.append(f"array data/{name} has rows {row}: {symbol} = {size}, "
                                    f"{known[1]} has {symbol} = {known[0]}")
                    break
        return problems

    def _scan(self, name: str, array, ends: np.ndarray | None) -> list[np.ndarray] | None:
        """Read every committed chunk of a step array (finite, checksummed); ``time_s``
        against the episode boundaries; the sum, sum of squares and sum of magnitudes of a
        :data:`STATS_ARRAYS` entry (else None)."""
        acc = None
        if name in STATS_ARRAYS:
            acc = [np.zeros(array.shape[-1]) for _ in range(3)]
        starts = None if ends is None else np.concatenate([[0], ends[:-1]])
        previous = None
        for start, values in self._chunks(array, name):
            if acc is not None:
                x = values.astype(np.float64).reshape(-1, array.shape[-1])
                acc[0] += x.sum(0)
                acc[1] += (x**2).sum(0)
                acc[2] += np.abs(x).sum(0)
            if name == "time_s" and starts is not None:
                steps = np.arange(start, start + len(values))
                first = np.isin(steps, starts)
                before = np.concatenate([[values[0] if previous is None else previous],
                                         values[:-1]])
                bad = np.flatnonzero(np.where(first, values != 0, ~(values > before)))
                if len(bad):
                    i = int(bad[0])
                    what = ("does not restart at 0 with its episode" if first[i] else
                            f"does not rise (after {_num(before[i])})")
                    raise DatasetError(f"{self.path}: array data/time_s {what} at "
                                       f"{self._where(start + i)}: {_num(values[i])}")
                previous = values[-1]
        return acc

    def _spot_check(self, name: str, array) -> None:
        """Every committed chunk file present; the last committed chunk read."""
        count = -(-self._length(name) // array.chunks[0])
        for index in range(count):
            key = self._chunk_file(array, index)
            if not key.is_file():
                raise DatasetError(f"{self.path}: chunk {key.relative_to(self.path)} is missing")
        for _ in self._chunks(array, name, first=max(count - 1, 0)):
            pass

    def _stats_problems(self, arrays: dict, sums: dict) -> list[str]:
        """The normalisation sums' counts and lengths against the arrays; against the sums
        recomputed by a full check (``sums``, per array)."""
        stats = self.attrs.get("stats_sums")
        if _stats_problem(stats) is not None:
            return []  # reported as such
        problems = []
        T = self.committed.steps
        for name in STATS_ARRAYS:
            if name not in arrays:
                continue
            shape, s = arrays[name].shape, stats[name]
            count = T * int(np.prod(shape[1:-1], dtype=np.int64))
            if s["count"] != count or len(s["sum"]) != shape[-1]:
                problems.append(f"zarr.json attribute stats_sums.{name} counts {s['count']} "
                                f"rows of {len(s['sum'])}, the committed {T} steps of "
                                f"data/{name} hold {count} of {shape[-1]}")
                continue
            if sums.get(name) is None:
                continue
            total, squares, magnitude = sums[name]
            tolerance = STATS_RTOL * magnitude + 1e-9
            if (np.any(np.abs(total - np.asarray(s["sum"])) > tolerance)
                    or np.any(np.abs(squares - np.asarray(s["sumsq"]))
                              > STATS_RTOL * squares + 1e-9)):
                problems.append(f"zarr.json attribute stats_sums.{name} does not match "
                                f"data/{name} (sum {_short(s['sum'])}, the data's "
                                f"{_short(np.round(total, 6).tolist())})")
        return problems

    def info(self) -> dict[str, Any]:
        """Episodes, steps, bytes on disk and the success share."""
        outcomes = self.read("episode_outcome")
        size = sum(f.stat().st_size for f in self.path.rglob("*") if f.is_file())
        E, T = self.committed.episodes, self.committed.steps
        return {"path": str(self.path), "episodes": E, "steps": T, "bytes": size,
                "bytes_per_step": size / T if T else 0.0,
                "success_share": float(np.mean(outcomes == OUTCOMES.index("success")))
                if E else 0.0,
                "platform": self.config.get("platform"), "arena": self.config.get("arena")}

    # --- writing ---------------------------------------------------------------------
    @classmethod
    def resume(cls, path: str | Path, config: dict[str, Any], episodes: int | None = None,
               content: Callable[[dict], Any] | None = None) -> DemoStore | None:
        """Open an existing store made with the same ``config`` for appending (what an
        interrupted writer left beyond the commit record is dropped); None when ``path`` is
        absent, an empty directory, or a store with no committed episode (what a run
        stopped during its first episode leaves: it is cleared).

        ``content`` maps a config to what it means (e.g. options filled in with their
        defaults): configs are equal when their contents are. The store is checked first,
        in full (:meth:`check`);
        when it already holds ``episodes`` episodes it is returned as it is, read-only.

        Raises:
            DatasetError: another config, a path that is not a pilot dataset, a store that
                fails its check, or one that cannot be written.
        """
        path = Path(path)
        if path.exists() and not path.is_dir():
            raise DatasetError(f"{path} is a file, not a store directory; use another --out")
        if not (path / "zarr.json").is_file():
            if path.exists() and any(path.iterdir()):
                raise DatasetError(f"{path} exists and is not a pilot dataset; use another "
                                   f"--out")
            return None
        store = cls(path)
        same = content or (lambda c: c)
        theirs, ours = same(store.config), same(config)
        if theirs != ours:
            changed = sorted(k for k in set(ours) | set(theirs)
                             if ours.get(k) != theirs.get(k))
            raise DatasetError(f"{path} was collected with other settings "
                               f"({', '.join(changed)}); use another --out")
        if store.committed.episodes == 0:
            others = sorted(p.name for p in path.iterdir()
                            if p.name not in ("zarr.json", "data", "meta")
                            and not p.name.endswith(".partial"))
            if others:
                raise DatasetError(f"{path} holds no committed episode and other files "
                                   f"({', '.join(others[:3])}); use another --out")
            _check_writable(path)
            store._clear()
            return None
        problems = store.check(full=True)
        if problems:
            more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
            raise DatasetError(f"{path}: will not extend a store that fails its check: "
                               f"{problems[0]}{more}")
        if episodes is not None and store.committed.episodes >= episodes:
            return store
        _check_writable(path)
        store = cls(path, mode="r+")
        store._truncate_uncommitted()
        return store

    def _clear(self) -> None:
        """Remove a store with no committed episode (its metadata and arrays only)."""
        for name in ("data", "meta"):
            if (self.path / name).is_dir():
                shutil.rmtree(self.path / name)
        for partial in self.path.glob("*.partial"):
            partial.unlink()
        (self.path / "zarr.json").unlink()

    @classmethod
    def create(cls, path: str | Path, config: dict[str, Any],
               first: Demonstration) -> DemoStore:
        """A new, empty store at ``path`` with the array shapes of ``first`` (not yet
        appended; an episode that a store could not take is refused before anything is
        written)."""
        import zarr

        first_seed = config.get("seed")
        problem = episode_problem(first, seed=first_seed if _is_count(first_seed) else None)
        if problem:
            error = ConfigError if problem.endswith("has no steps") else DatasetError
            raise error(f"{path}: {problem}; refused, nothing was written")
        root = zarr.open_group(Path(path), mode="w-")
        for name, (dtype, _) in STEP_ARRAYS.items():
            row = first.steps[name].shape[1:]
            root.create_array(f"data/{name}", shape=(0, *row), dtype=dtype,
                              chunks=(_steps_per_chunk(row, dtype), *row),
                              compressors=_codecs(), fill_value=0)
        for name, dtype in META_ARRAYS.items():
            root.create_array(f"meta/{name}", shape=(0,), dtype=dtype, chunks=(META_CHUNK,),
                              compressors=_codecs(), fill_value=0)
        sums = {name: {"count": 0, "sum": np.zeros(first.steps[name].shape[-1]).tolist(),
                       "sumsq": np.zeros(first.steps[name].shape[-1]).tolist()}
                for name in STATS_ARRAYS}
        root.update_attributes({
            "format": FORMAT, "schema_version": SCHEMA_VERSION, "config": config,
            "arrays": {name: doc for name, (_, doc) in STEP_ARRAYS.items()},
            "bounds": {"velocity": np.asarray(first.velocity_bound, dtype=float).tolist(),
                       "acceleration": np.asarray(first.acceleration_bound,
                                                  dtype=float).tolist(),
                       "min_speed": float(first.min_speed)},
            "stats_sums": sums, "committed": {"episodes": 0, "steps": 0}})
        return cls(path, mode="r+")

    def _truncate_uncommitted(self) -> None:
        """Drop what an interrupted writer appended beyond the commit record."""
        for partial in self.path.rglob("*.partial"):
            partial.unlink()  # a chunk write killed before its rename
        E, T = self.committed.episodes, self.committed.steps
        for name in (*META_ARRAYS, *STEP_ARRAYS):
            array = self.array(name)
            keep = E if name in META_ARRAYS else T
            if array.shape[0] > keep:
                chunk_end = min(-(-keep // array.chunks[0]) * array.chunks[0], array.shape[0])
                if chunk_end > keep:
                    array[keep:chunk_end] = 0  # as an uninterrupted run leaves it
                array.resize((keep, *array.shape[1:]))

    def append(self, demo: Demonstration) -> None:
        """Append one episode and commit it (see the module docstring). An episode the store
        cannot take — a non-finite value, rows of another shape, a missing array, other
        bounds, not the next seed — is refused with :class:`DatasetError` before anything is
        written."""
        E, T = self.committed.episodes, self.committed.steps
        arrays = {name: self.array(name) for name in STEP_ARRAYS}
        first_seed = self.config.get("seed")
        problem = episode_problem(demo, {name: a.shape[1:] for name, a in arrays.items()},
                                  self.bounds, first_seed + E if _is_count(first_seed) else None)
        if problem:  # an episode without steps stays a ConfigError, as it always was
            error = ConfigError if problem.endswith("has no steps") else DatasetError
            raise error(f"{self.path}: {problem}; refused, the store keeps its {E} committed "
                        f"episodes")
        stats = self.attrs.get("stats_sums")
        problem = _stats_problem(stats)
        if problem:
            raise DatasetError(f"{self.path}: {problem}")
        L = demo.length
        for name, array in arrays.items():
            array.resize((T + L, *array.shape[1:]))
            array[T:T + L] = np.asarray(demo.steps[name]).astype(STEP_ARRAYS[name][0])
        meta = {"episode_ends": T + L, "episode_seed": int(demo.seed),
                "episode_outcome": OUTCOMES.index(demo.outcome)}
        for name, value in meta.items():
            array = self.array(name)
            array.resize((E + 1,))
            array[E] = value
        sums = json.loads(json.dumps(stats))  # a copy
        for name in STATS_ARRAYS:
            x = np.asarray(demo.steps[name]).astype(np.float64)
            x = x.reshape(-1, x.shape[-1])
            s = sums[name]
            s["count"] += len(x)
            s["sum"] = (np.asarray(s["sum"]) + x.sum(0)).tolist()
            s["sumsq"] = (np.asarray(s["sumsq"]) + (x**2).sum(0)).tolist()
        self._commit(Committed(E + 1, T + L), sums)

    def _commit(self, committed: Committed, sums: dict) -> None:
        """The commit point: one atomic rewrite of the group's zarr.json."""
        record = {"episodes": committed.episodes, "steps": committed.steps}
        self.root.update_attributes({"stats_sums": sums, "committed": record})
        self.attrs.update(stats_sums=sums, committed=record)
        self.committed = committed
        self._ends = None

    def __repr__(self) -> str:
        return (f"DemoStore({str(self.path)!r}, episodes={self.committed.episodes}, "
                f"steps={self.committed.steps})")


def _is_group(meta: Path) -> bool:
    """``meta`` is a readable zarr v3 group's zarr.json."""
    try:
        doc = json.loads(meta.read_text())
    except (OSError, UnicodeDecodeError, ValueError):
        return False
    return isinstance(doc, dict) and doc.get("zarr_format") == 3 and doc.get(
        "node_type") == "group"


def _check_writable(path: Path) -> None:
    """DatasetError unless a file can be made in ``path`` and its arrays' folders."""
    import os

    for folder in (path, path / "data", path / "meta"):
        if folder.is_dir() and not os.access(folder, os.W_OK | os.X_OK):
            raise DatasetError(f"{path}: the store is read-only ({folder} cannot be written); "
                               f"nothing was changed")
    try:
        with tempfile.TemporaryFile(dir=path):
            pass
    except OSError as err:
        raise DatasetError(f"{path}: the store is read-only ({err.strerror}); nothing was "
                           f"changed") from None


def describe(info: dict[str, Any]) -> str:
    """``pilot dataset info`` text."""
    return (f"{info['path']}: {info['platform']}/{info['arena']}, {info['episodes']} episodes, "
            f"{info['steps']} steps, {info['bytes'] / 2**20:.1f} MiB on disk "
            f"({info['bytes_per_step']:.0f} B/step), success {100 * info['success_share']:.1f} %")
