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
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pilot.data.schema import OUTCOMES, STEP_ARRAYS, Demonstration
from pilot.errors import ConfigError, DatasetError
from pilot.validation import check_format

FORMAT = "pilot-demonstrations"
SCHEMA_VERSION = 1
META_ARRAYS = {"episode_ends": "int64", "episode_seed": "int64", "episode_outcome": "uint8"}
#: arrays whose mean and std are kept as normalisation statistics
STATS_ARRAYS = ("velocity_h", "goal_h", "control_points_h", "accel_cmd_h")
STEP_CHUNK_BYTES = 4 << 20  # about 4 MiB of raw data per chunk
META_CHUNK = 4096


def _codecs():
    from zarr.codecs import BloscCodec, Crc32cCodec

    return [BloscCodec(cname="zstd", clevel=3, shuffle="bitshuffle"), Crc32cCodec()]


def _steps_per_chunk(row_shape: tuple[int, ...], dtype: str) -> int:
    row_bytes = int(np.prod(row_shape, dtype=np.int64)) * np.dtype(dtype).itemsize
    return max(64, min(4096, STEP_CHUNK_BYTES // max(row_bytes, 1)))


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
        if not (self.path / "zarr.json").is_file():
            raise DatasetError(f"{self.path}: not a pilot dataset (no zarr.json)")
        try:
            self.root = zarr.open_group(self.path, mode=mode)
            attrs = dict(self.root.attrs)
        except Exception as err:  # zarr raises many kinds on a broken store
            raise DatasetError(f"{self.path}: not a readable zarr store ({err})") from None
        check_format(self.path, attrs, FORMAT, SCHEMA_VERSION, "pilot dataset", DatasetError)
        self.attrs = attrs
        record = attrs["committed"]
        self.committed = Committed(int(record["episodes"]), int(record["steps"]))

    # --- reading ---------------------------------------------------------------------
    @property
    def config(self) -> dict[str, Any]:
        return self.attrs["config"]

    def array(self, name: str):
        import zarr

        group = "meta" if name in META_ARRAYS else "data"
        with zarr.config.set({"array.write_empty_chunks": True}):  # every chunk on disk
            return self.root[f"{group}/{name}"]

    def read(self, name: str) -> np.ndarray:
        """The committed part of one array, read chunk by chunk; a chunk that is missing or
        fails its checksum raises :class:`DatasetError` naming the store and the chunk."""
        array = self.array(name)
        length = self.committed.episodes if name in META_ARRAYS else self.committed.steps
        out = np.empty((length, *array.shape[1:]), dtype=array.dtype)
        step = array.chunks[0]
        for index, start in enumerate(range(0, length, step)):
            stop = min(start + step, length)
            key = self._chunk_file(array, index)
            if not key.is_file():
                raise DatasetError(f"{self.path}: chunk {key.relative_to(self.path)} is missing")
            try:
                out[start:stop] = array[start:stop]
            except Exception as err:
                raise DatasetError(f"{self.path}: chunk {key.relative_to(self.path)} is "
                                   f"corrupt ({err})") from None
        return out

    def _chunk_file(self, array, index: int) -> Path:
        key = array.metadata.encode_chunk_key((index,) + (0,) * (array.ndim - 1))
        return self.path / array.path / key

    def episode_ends(self) -> np.ndarray:
        return self.read("episode_ends")

    def stats(self) -> dict[str, dict[str, list]]:
        """Per-component mean and std of :data:`STATS_ARRAYS` over the committed steps."""
        out = {}
        for name, s in self.attrs["stats_sums"].items():
            count = max(s["count"], 1)
            mean = np.asarray(s["sum"]) / count
            var = np.maximum(np.asarray(s["sumsq"]) / count - mean**2, 0.0)
            out[name] = {"mean": mean.tolist(), "std": np.sqrt(var).tolist()}
        return out

    def check(self) -> list[str]:
        """Every problem found, one line each (empty: the store is sound): array lengths
        against ``episode_ends``, and every committed chunk read and checksummed."""
        problems = []
        E, T = self.committed.episodes, self.committed.steps
        for name in (*META_ARRAYS, *STEP_ARRAYS):
            try:
                array = self.array(name)
            except Exception:
                problems.append(f"array {name} is missing")
                continue
            need = E if name in META_ARRAYS else T
            if array.shape[0] < need:
                problems.append(f"array {name} has {array.shape[0]} rows, the commit record "
                                f"needs {need}")
                continue
            try:
                values = self.read(name)
            except DatasetError as err:
                problems.append(str(err).removeprefix(f"{self.path}: "))
                continue
            if name == "episode_ends":
                if E and (values[-1] != T or np.any(np.diff(values) <= 0) or values[0] <= 0):
                    problems.append(f"episode_ends {values.tolist()[:5]}… is not increasing "
                                    f"to {T}")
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
    def resume(cls, path: str | Path, config: dict[str, Any]) -> DemoStore | None:
        """Open an existing store made with the same ``config`` for appending (what an
        interrupted writer left beyond the commit record is dropped); None when ``path`` is
        absent or an empty directory. Another config, or a directory that is not a pilot
        dataset: :class:`DatasetError`."""
        path = Path(path)
        if not (path / "zarr.json").is_file():
            if path.exists() and any(path.iterdir()):
                raise DatasetError(f"{path} exists and is not a pilot dataset; use another "
                                   f"--out")
            return None
        store = cls(path, mode="r+")
        if store.config != config:
            changed = sorted(k for k in set(config) | set(store.config)
                             if config.get(k) != store.config.get(k))
            raise DatasetError(f"{path} was collected with other settings "
                               f"({', '.join(changed)}); use another --out")
        store._truncate_uncommitted()
        return store

    @classmethod
    def create(cls, path: str | Path, config: dict[str, Any],
               first: Demonstration) -> DemoStore:
        """A new, empty store at ``path`` with the array shapes of ``first`` (not yet
        appended)."""
        import zarr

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
            "bounds": {"velocity": first.velocity_bound.tolist(),
                       "acceleration": first.acceleration_bound.tolist(),
                       "min_speed": first.min_speed},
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
        """Append one episode and commit it (see the module docstring)."""
        E, T = self.committed.episodes, self.committed.steps
        L = demo.length
        if L == 0:
            raise ConfigError(f"episode seed {demo.seed} has no steps")
        for name in STEP_ARRAYS:
            values = demo.steps[name]
            array = self.array(name)
            if values.shape[1:] != array.shape[1:]:
                raise DatasetError(f"{self.path}: {name} rows are {array.shape[1:]}, episode "
                                   f"seed {demo.seed} has {values.shape[1:]}")
            array.resize((T + L, *array.shape[1:]))
            array[T:T + L] = values
        meta = {"episode_ends": T + L, "episode_seed": demo.seed,
                "episode_outcome": OUTCOMES.index(demo.outcome)}
        for name, value in meta.items():
            array = self.array(name)
            array.resize((E + 1,))
            array[E] = value
        sums = json.loads(json.dumps(self.attrs["stats_sums"]))  # a copy
        for name in STATS_ARRAYS:
            x = demo.steps[name].astype(np.float64)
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

    def __repr__(self) -> str:
        return (f"DemoStore({str(self.path)!r}, episodes={self.committed.episodes}, "
                f"steps={self.committed.steps})")


def describe(info: dict[str, Any]) -> str:
    """``pilot dataset info`` text."""
    return (f"{info['path']}: {info['platform']}/{info['arena']}, {info['episodes']} episodes, "
            f"{info['steps']} steps, {info['bytes'] / 2**20:.1f} MiB on disk "
            f"({info['bytes_per_step']:.0f} B/step), success {100 * info['success_share']:.1f} %")
