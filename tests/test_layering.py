"""The package's floors stay one-way: the command line on top, then sweeps, then experiments,
then the stages and writers, then the physics and numerics. A module may import its own floor
(within limits below) and any floor under it, never one above; the rooms form no import circle.

Imports are read from the source (every ``import`` statement, also those inside functions),
so a deferred import cannot hide an arrow that runs back up.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "pipeline"

#: Rooms by floor, top first. A room is a top-level module or subpackage of ``pipeline``.
FLOORS = (
    ("cli",),
    ("sweep",),
    ("experiments",),
    ("scenario", "instruments", "reconstruct", "analysis", "outputs", "results", "published",
     "flight_record"),
    ("atmosphere", "airframe", "flight", "turbojet", "data", "documents", "interrupts", "lazy"),
)
FLOOR_OF = {room: level for level, rooms in enumerate(FLOORS) for room in rooms}


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> set[str]:
    """Every ``pipeline.…`` module a file imports (absolute or relative)."""
    module = _module_name(path)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.rsplit(".", node.level - 1)[0] if node.level > 1 else package
                target = f"{base}.{node.module}" if node.module else base
            else:
                target = node.module or ""
            found.add(target)
            found.update(f"{target}.{alias.name}" for alias in node.names)
    return {name for name in found if name == "pipeline" or name.startswith("pipeline.")}


def _room(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


def _arrows() -> list[tuple[str, str, str]]:
    """(importing module, imported module, imported room) for every cross-room import."""
    arrows = []
    for path in sorted(PACKAGE.rglob("*.py")):
        module = _module_name(path)
        for target in sorted(_imports(path)):  # a set: sorted, so every xdist worker agrees
            room = _room(target)
            if room is not None and room in FLOOR_OF and room != _room(module):
                arrows.append((module, target, room))
    return arrows


ARROWS = _arrows()


def test_every_room_has_a_floor():
    rooms = {p.stem if p.is_file() else p.name for p in PACKAGE.iterdir()}
    rooms = {r for r in rooms if not r.startswith("_") and not r.startswith(".")}
    assert rooms - set(FLOOR_OF) == set(), "a new module needs a floor in FLOORS"


def test_the_floors_are_really_read():
    # Guards the test itself: the parser must see the known arrows, else every rule passes.
    assert ("pipeline.cli", "pipeline.experiments.study", "experiments") in ARROWS
    assert any(m.startswith("pipeline.experiments.") and r == "flight" for m, _, r in ARROWS)


@pytest.mark.parametrize("module, target, room", ARROWS)
def test_no_arrow_runs_back_up(module, target, room):
    own = FLOOR_OF[_room(module)]
    assert FLOOR_OF[room] >= own, f"{module} imports {target}: floor {FLOOR_OF[room]} over {own}"


def test_writers_import_no_experiment_and_no_sweep():
    bad = [(m, t) for m, t, r in ARROWS if _room(m) == "outputs" and r in ("experiments", "sweep")]
    assert bad == []


def test_rooms_form_no_import_circle():
    graph: dict[str, set[str]] = {}
    for module, _, room in ARROWS:
        graph.setdefault(_room(module), set()).add(room)

    def reaches(start: str, goal: str, seen: set[str]) -> bool:
        for nxt in graph.get(start, ()):
            if nxt == goal or (nxt not in seen and reaches(nxt, goal, seen | {nxt})):
                return True
        return False

    circles = sorted(room for room in graph if reaches(room, room, {room}))
    assert circles == [], f"rooms on an import circle: {circles}"
