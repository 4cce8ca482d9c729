"""The import graph: imports go one way (no cycle, in the library or in cli/), and the library
never imports click (the CLI is a thin layer over it)."""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("auvmission", "cli")


def _module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(tree: ast.AST, modules: set[str], package: str) -> set[str]:
    """The project modules a module imports when it runs (at the top or inside a function;
    ``if TYPE_CHECKING:`` blocks, which never run, are left out)."""
    found: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:  # relative: from the module's own package
                base = ".".join(
                    [*package.split(".")[: len(package.split(".")) - node.level + 1], base]
                ).strip(".")
            found.add(base)
            found.update(f"{base}.{alias.name}" for alias in node.names if f"{base}.{alias.name}" in modules)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return {name for name in found if name in modules}


def import_graph() -> dict[str, set[str]]:
    """Module -> the project modules it imports."""
    paths = {_module_name(p): p for pkg in PACKAGES for p in sorted((ROOT / pkg).rglob("*.py"))}
    modules = set(paths)
    graph = {}
    for name, path in paths.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        graph[name] = _imports(ast.parse(path.read_text(), str(path)), modules, package) - {name}
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def strong(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            strong(v)
    return found


def test_the_cycle_finder_finds_a_cycle() -> None:
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []
    tree = ast.parse(
        "import x.y\nfrom x import z\nif TYPE_CHECKING:\n    import x.w\ndef f():\n    import x.v\n"
    )
    assert _imports(tree, {"x.y", "x.z", "x.w", "x.v", "x"}, "x") == {"x.y", "x.z", "x", "x.v"}


def test_the_graph_sees_the_project() -> None:
    graph = import_graph()
    assert "auvmission.errors" in graph["auvmission.config"]
    assert "auvmission.survey" in graph["cli.planning"]  # an import inside a command counts
    assert "auvmission.certainty" not in graph["auvmission"]  # the lazy names are not imports


def test_no_import_cycle_in_the_library() -> None:
    graph = import_graph()
    library = {
        k: {m for m in v if m.startswith("auvmission")}
        for k, v in graph.items()
        if k.startswith("auvmission")
    }
    assert cycles(library) == []


def test_no_import_cycle_in_the_cli() -> None:
    assert cycles(import_graph()) == []


def test_the_cli_imports_one_way() -> None:
    """main registers the commands; the command modules import options, never main or each
    other's commands (plan --upload borrows vehicle's upload at run time: downwards too)."""
    graph = import_graph()
    commands = ("cli.planning", "cli.evaluation", "cli.vehicle")
    assert set(commands) <= graph["cli.main"]
    for name in (*commands, "cli.options"):
        assert "cli.main" not in graph[name], name
    for name in ("cli.planning", "cli.evaluation"):
        assert name not in graph["cli.vehicle"] and name not in graph["cli.options"]
    assert "cli.evaluation" not in graph["cli.planning"] and "cli.planning" not in graph["cli.evaluation"]
    assert "cli.vehicle" not in graph["cli.options"] and "cli.vehicle" not in graph["cli.evaluation"]


def test_library_never_imports_click() -> None:
    for path in sorted((ROOT / "auvmission").rglob("*.py")):
        tree = ast.parse(path.read_text(), str(path))
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level:
                names = [node.module or ""]
            assert not any(n == "click" or n.startswith("click.") for n in names), (
                f"{path.name} imports click"
            )


def _layout_steps() -> list[set[str]]:
    """The README's Layout table: the library's modules, step by step, top first."""
    text = (ROOT / "README.md").read_text()
    table = text.split("## Layout", 1)[1].split("| step | modules |", 1)[1].split("\n\n", 1)[0]
    steps = []
    for row in table.splitlines()[2:]:
        modules_cell = row.split("|")[2]
        steps.append(set(re.findall(r"`([a-z_]+)`", modules_cell)))
    return steps


def test_the_readme_layout_lists_every_module_and_imports_go_down_it() -> None:
    steps = _layout_steps()
    step = {module: k for k, modules in enumerate(steps) for module in modules}
    modules = {p.stem for p in (ROOT / "auvmission").glob("*.py")} - {"__init__", "__main__"}
    assert set(step) == modules, (
        f"in the README's layout but not the code, or the reverse: {set(step) ^ modules}"
    )
    upward = sorted(
        (name, dep)
        for name, deps in import_graph().items()
        if name.startswith("auvmission.")
        for dep in deps
        if dep.startswith("auvmission.") and step[dep.split(".")[1]] > step[name.split(".")[1]]
    )
    assert upward == [], f"imports up the README's layout: {upward}"


def test_every_command_has_the_net() -> None:
    """Commands registered from their modules are the net's commands (an unexpected exception
    ends in one line), as those the group creates itself would be."""
    from cli.main import main
    from cli.net import NetCommand

    assert main.commands and all(isinstance(c, NetCommand) for c in main.commands.values())
