#!/usr/bin/env python3
"""Read a gearscope recording back with the Rerun SDK (0.36) and assert that the
entities and archetypes a user needs are there. Usage: check_rrd.py FILE.rrd"""
import sys


REQUIRED = {
    "/gears/pinion": "Mesh3D",
    "/gears/gear_axis/gear": "Mesh3D",
    "/gears/contact_lines": "LineStrips3D",
    "/gears/mesh_force": "Arrows3D",
    "/plane_of_action/contact_lines": "LineStrips2D",
    "/stiffness/healthy": "Scalars",
    "/stiffness/faulty": "Scalars",
    "/response/dte/healthy": "Scalars",
    "/response/dte/faulty": "Scalars",
    "/response/acceleration/faulty": "Scalars",
    "/spectrum/acceleration/faulty": "BarChart",
    "/spectrum/acceleration/healthy": "BarChart",
    "/spectrum/envelope/faulty": "BarChart",
    "/spectrum/short_time": "BarChart",
    "/notes/guide": "TextDocument",
    "/notes/indicators": "TextDocument",
}


def main(path: str) -> int:
    from rerun.experimental import RrdReader

    reader = RrdReader(path)
    recs = reader.recordings()
    if not recs:
        print("no recording store in the file", file=sys.stderr)
        return 1
    if not reader.blueprints():
        print("no blueprint stored in the file", file=sys.stderr)
        return 1
    seen: dict[str, set[str]] = {}
    timelines: set[str] = set()
    for chunk in reader.stream(store=recs[0]).to_chunks():
        timelines.update(chunk.timeline_names)
        for field in chunk.to_record_batch().schema:
            arch = (field.metadata or {}).get(b"rerun:archetype", b"").decode()
            if arch:
                seen.setdefault(chunk.entity_path, set()).add(arch.rsplit(".", 1)[-1])
    missing = [f"{e} ({a})" for e, a in REQUIRED.items() if a not in seen.get(e, set())]
    if "time" not in timelines:
        missing.append("timeline `time`")
    if missing:
        print("missing: " + ", ".join(missing), file=sys.stderr)
        print("present: " + ", ".join(f"{e}={sorted(a)}" for e, a in sorted(seen.items())), file=sys.stderr)
        return 1
    print(f"ok: {len(REQUIRED)} required entities with their archetypes among {len(seen)}, timeline `time`, blueprint stored")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
