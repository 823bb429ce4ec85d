"""The layout stays walkable: no import cycles, no module over 400 lines, one table entry for
every BSDF and light kind with the shared interface (docs/architecture.md)."""

from __future__ import annotations

import ast
import inspect

import pytest

from gi_pathtracer import bsdfs, lights
from gi_pathtracer.lights.base import Emitter
from gi_pathtracer.scene.model import BSDFKind, LightKind

from support.paths import ROOT

SRC = ROOT / "src"
PACKAGE = "gi_pathtracer"
MAX_LINES = 400


def module_name(path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph() -> dict[str, set[str]]:
    """{module: package modules it imports}, counting every import statement in the file, also
    those inside functions (a lazy import still ties the two modules together)."""
    paths = {module_name(p): p for p in SRC.rglob("*.py")}
    graph = {}
    for name, path in paths.items():
        package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
        deps = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                deps |= {a.name for a in node.names}
            elif isinstance(node, ast.ImportFrom):
                base = package[: len(package) - node.level + 1] if node.level else []
                target = ".".join(base + ([node.module] if node.module else []))
                deps.add(target)
                deps |= {f"{target}.{a.name}" for a in node.names}  # `from . import bsdfs`
        graph[name] = {d for d in deps if d in paths and d != name}
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_cycles():
    graph = import_graph()
    assert len(graph) > 40 and "gi_pathtracer.renderer" in graph  # the walk found the package
    assert cycles(graph) == []


def test_the_cycle_finder_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_backends_import_neither_each_other_nor_render():
    graph = import_graph()
    threads, dask = "gi_pathtracer.driver.threads", "gi_pathtracer.driver.distributed"
    assert not graph[threads] & {dask, "gi_pathtracer.renderer"}
    assert not graph[dask] & {threads, "gi_pathtracer.renderer"}


@pytest.mark.parametrize("path", sorted(SRC.rglob("*.py")), ids=lambda p: str(p.relative_to(SRC)))
def test_no_module_is_over_400_lines(path):
    n = len(path.read_text().splitlines())
    assert n <= MAX_LINES, f"{path.relative_to(SRC)} has {n} lines: split it by concern"


def test_every_bsdf_kind_has_a_module_with_the_shared_interface():
    assert set(bsdfs.BSDFS) == set(BSDFKind)
    for kind, module in bsdfs.BSDFS.items():
        for fn, params in (("f", 5), ("pdf", 4), ("sample_f", 5)):
            sig = inspect.signature(getattr(module, fn))
            assert list(sig.parameters)[:2] == ["materials", "m"], (kind, fn)
            assert len(sig.parameters) == params, (kind, fn)
        for flag in ("IS_DELTA", "DIRECTION_INDEPENDENT", "REFRACTIVE"):
            assert isinstance(getattr(module, flag), bool), (kind, flag)


def test_every_light_kind_has_an_emitter():
    assert set(lights.EMITTERS) == set(LightKind)
    for kind, cls in lights.EMITTERS.items():
        assert issubclass(cls, Emitter), kind
        assert cls.sample_L is not Emitter.sample_L, f"{kind} does not sample"


def where_is_table() -> dict[str, str]:
    """{question: answer cell} of docs/architecture.md's "Where is ...?" table."""
    text = (ROOT / "docs" / "architecture.md").read_text()
    section = text.split("## Where is ...?", 1)[1].split("\n## ", 1)[0]
    rows = [
        line.split("|")[1:3] for line in section.splitlines() if line.startswith("| ") and "---" not in line
    ]
    return {q.strip(): a.strip() for q, a in rows[1:]}


def named_place(ref: str):
    """The object a ``path: Name.attr`` reference names (path relative to src/gi_pathtracer)."""
    import importlib

    path, _, attrs = ref.partition(":")
    path = path.strip().rstrip("/")
    file = SRC / PACKAGE / path
    assert file.exists() or file.with_suffix("").is_dir(), f"{path} does not exist"
    module = importlib.import_module(f"{PACKAGE}.{path.removesuffix('.py').replace('/', '.')}")
    obj = module
    for name in filter(None, attrs.strip().split(".")):
        assert hasattr(obj, name), f"{path} has no {attrs.strip()}"
        obj = getattr(obj, name)
    return obj


@pytest.mark.parametrize(
    "question",
    [
        "where is light sampled?",
        "where is Russian roulette?",
        "what does `-o` keep?",
        "where are the CS184 quirks?",
        "where are the estimator's terms?",
    ],
)
def test_where_is_names_one_file_that_exists(question):
    """The doc's "where is ...?" answers name one file (and the object in it) for each of light
    sampling, Russian roulette, what -o keeps and the quirks, and each named place exists."""
    import re

    answer = where_is_table()[question]
    refs = re.findall(r"`([^`]+)`", answer)
    assert refs, answer
    first = refs[0]
    assert first.split(":")[0].endswith(".py"), f"{question}: {first} is not one file"
    named_place(first)


def test_every_where_is_reference_exists():
    """Every ``dir/file.py`` or ``file.py: Name`` reference in the "where is ...?" table names a
    real file (and object)."""
    import re

    checked = 0
    for answer in where_is_table().values():
        for ref in re.findall(r"`([a-z_/]+\.py(?:: [A-Za-z_.]+)?)`", answer):
            if "/" in ref or ":" in ref:  # a bare name inside "check/ (`compare.py`, ...)" is relative
                named_place(ref)
                checked += 1
    assert checked > 15
