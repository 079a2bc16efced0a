"""Reading a written ``.rrd`` back with Rerun's own reader (``rerun.chunk.RrdReader``).

An implementation independent of the writer's Python side: the tests compare what it
returns with the source data.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import rerun as rr
from rerun.chunk import RrdReader

NS = 1_000_000_000


class Recording:
    """The chunks of an .rrd file's recording, with per-entity lookups."""

    def __init__(self, path: Path) -> None:
        reader = RrdReader(path)
        self.recordings = reader.recordings()
        self.blueprints = reader.blueprints()
        self.chunks = list(reader.stream())
        self.blueprint_chunks = list(reader.stream(store=self.blueprints[0])) if self.blueprints else []

    @property
    def name(self) -> str:
        """The recording's name (``RecordingInfo:name`` of ``/__properties``)."""
        for chunk in self.chunks:
            batch = chunk.to_record_batch()
            if chunk.entity_path == "/__properties" and "RecordingInfo:name" in batch.schema.names:
                return batch.column("RecordingInfo:name").to_pylist()[-1][0]
        raise AssertionError("the recording has no name")

    def entities(self) -> set[str]:
        return {c.entity_path for c in self.chunks}

    def rows(self, entity: str, component: str, *, static: bool | None = None,
             timeline: str = "sim_time") -> list[tuple]:
        """``(time ns or None, value)`` rows of one component, sorted by time."""
        rows = []
        for chunk in self.chunks:
            if chunk.entity_path != entity or (static is not None and chunk.is_static != static):
                continue
            batch = chunk.to_record_batch()
            if component not in batch.schema.names:
                continue
            values = batch.column(component).to_pylist()
            if chunk.is_static:
                times = [None] * len(values)
            else:
                times = batch.column(timeline).cast(pa.int64()).to_pylist()
            rows += zip(times, values, strict=True)
        return sorted(rows, key=lambda r: -1 if r[0] is None else r[0])

    def timelines(self, entity: str) -> set[str]:
        """The timelines an entity's temporal chunks are on."""
        names = set()
        for chunk in self.chunks:
            if chunk.entity_path == entity and not chunk.is_static:
                names |= {n for n in chunk.to_record_batch().schema.names if n in ("sim_time", "log_time")}
        return names

    def static(self, entity: str, component: str):
        rows = self.rows(entity, component, static=True)
        assert rows, f"no static {component} on {entity}"
        return rows[-1][1]

    def times(self, entity: str, component: str, timeline: str = "sim_time") -> np.ndarray:
        """Seconds (``sim_time``) or ns (``log_time``) of an entity's temporal rows."""
        t = np.array([r[0] for r in self.rows(entity, component, static=False, timeline=timeline)])
        return t / NS if timeline == "sim_time" else t

    def series(self, entity: str) -> tuple[np.ndarray, np.ndarray]:
        rows = self.rows(entity, "Scalars:scalars", static=False)
        assert rows, f"no scalars on {entity}"
        return np.array([r[0] for r in rows]) / NS, np.array([r[1][0] for r in rows])

    def blueprint_rows(self) -> dict[str, dict[str, list]]:
        """Blueprint entity -> component -> last value."""
        out: dict[str, dict[str, list]] = {}
        for chunk in self.blueprint_chunks:
            batch = chunk.to_record_batch()
            for name in batch.schema.names:
                if ":" in name:
                    out.setdefault(chunk.entity_path, {})[name] = batch.column(name).to_pylist()[-1]
        return out

    def views(self) -> dict[str, str]:
        """Blueprint views: space origin -> class identifier."""
        return {
            v["ViewBlueprint:space_origin"][0]: v["ViewBlueprint:class_identifier"][0]
            for v in self.blueprint_rows().values()
            if "ViewBlueprint:space_origin" in v and "ViewBlueprint:class_identifier" in v
        }

    def view_names(self) -> dict[str, str]:
        """Blueprint views: space origin -> display name."""
        return {
            v["ViewBlueprint:space_origin"][0]: v["ViewBlueprint:display_name"][0]
            for v in self.blueprint_rows().values()
            if "ViewBlueprint:space_origin" in v and "ViewBlueprint:display_name" in v
        }

    def hidden(self) -> set[str]:
        """Entity paths a view's overrides hide (``EntityBehavior(visible=False)``)."""
        out = set()
        for entity, comps in self.blueprint_rows().items():
            if comps.get("EntityBehavior:visible") == [False] and "/ViewContents/overrides/" in entity:
                out.add("/" + entity.split("/ViewContents/overrides/", 1)[1].removesuffix("/visualizers"))
        return out


def unpack_rgba(packed: list[int]) -> np.ndarray:
    """Rerun stores a colour as one uint32 0xRRGGBBAA."""
    p = np.asarray(packed, dtype=np.uint32)
    return np.stack([(p >> 24) & 255, (p >> 16) & 255, (p >> 8) & 255, p & 255], axis=-1).astype(np.uint8)


def path_of(*parts: str) -> str:
    return "/" + "/".join(rr.escape_entity_path_part(p) for p in parts)


def rotate(quaternion_xyzw: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``v`` turned by unit quaternions ``(x, y, z, w)``, shapes ``(m, 4)`` and ``(3,)``."""
    q = np.asarray(quaternion_xyzw, dtype=float)
    u, w = q[:, :3], q[:, 3:]
    v = np.broadcast_to(np.asarray(v, dtype=float), u.shape)
    return v + 2 * np.cross(u, np.cross(u, v) + w * v)
