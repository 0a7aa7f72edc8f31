"""The package's structure, held against the code: layers that point one way, no
import of the package's face from inside, small modules and functions, no copied
blocks. (The layers are declared in ``pyproject.toml`` for import-linter.)"""

import ast
import pathlib
import shutil
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "dualrotor_jax"
MODULES = sorted(PACKAGE.rglob("*.py"))

#: The limits the architecture issue set: modules under ~500 lines, functions under ~80
#: (code lines: a function's docstring is not counted).
MAX_MODULE_LINES = 500
MAX_FUNCTION_LINES = 80
#: A block of this many lines may not appear twice in the package.
DUPLICATE_LINES = 6


def _lint_imports() -> str | None:
    exe = pathlib.Path(sys.executable).with_name("lint-imports")
    return str(exe) if exe.exists() else shutil.which("lint-imports")


def test_layer_contracts_hold():
    """``lint-imports``: the layers of pyproject.toml, and pure-JAX physics and engine."""
    exe = _lint_imports()
    if exe is None:  # pragma: no cover - the test extra installs it
        pytest.fail("lint-imports (import-linter) is not installed; install the test extra.")
    run = subprocess.run([exe, "--no-cache"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout[-4000:] + run.stderr[-2000:]
    assert "0 broken" in run.stdout


def _imports_of(path: pathlib.Path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield node.lineno, alias.name, None
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = list(path.relative_to(ROOT).with_suffix("").parts)
                base = parts[: len(parts) - node.level]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            for alias in node.names:
                yield node.lineno, module, alias.name


@pytest.mark.parametrize("path", [p for p in MODULES if p.name not in ("__init__.py", "__main__.py")], ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_module_imports_the_package_face(path):
    """Internal modules import the rooms they need, never ``dualrotor_jax`` itself
    (whose ``__init__`` imports everything: the arrow would run back up)."""
    for line, module, name in _imports_of(path):
        if module == "dualrotor_jax":
            target = PACKAGE / f"{name}.py"
            folder = PACKAGE / str(name)
            assert target.exists() or folder.is_dir(), f"{path.name}:{line} imports {name!r} from the package root"


def test_version_has_one_place():
    from dualrotor_jax import _version

    import dualrotor_jax

    assert dualrotor_jax.__version__ == _version.__version__
    hits = [p for p in MODULES if "__version__ = " in p.read_text() and p.name != "_version.py"]
    assert not hits, f"__version__ assigned outside _version.py: {hits}"


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_modules_and_functions_are_small(path):
    text = path.read_text()
    assert text.count("\n") <= MAX_MODULE_LINES, f"{path.name}: {text.count(chr(10))} lines"
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            length = node.end_lineno - node.lineno + 1
            doc = node.body[0] if node.body and isinstance(node.body[0], ast.Expr) and isinstance(getattr(node.body[0], "value", None), ast.Constant) else None
            if doc is not None and isinstance(doc.value.value, str):  # a docstring is not code
                length -= doc.end_lineno - doc.lineno + 1
            assert length <= MAX_FUNCTION_LINES, f"{path.name}: {node.name} is {length} lines"


def _code_lines(path: pathlib.Path) -> list[tuple[str, int]]:
    """Stripped lines that carry code (no blanks, comments, imports or lone brackets)."""
    out = []
    for i, line in enumerate(path.read_text().splitlines(), 1):
        s = line.strip()
        if not s or s.startswith(("#", "from ", "import ")) or s in (")", "]", "}", "),", "],", "},", '"""'):
            continue
        out.append((s, i))
    return out


def test_no_block_is_written_twice():
    """No run of six code lines appears twice in the package (the same lines copied)."""
    seen: dict[tuple, tuple[pathlib.Path, int, str]] = {}
    for path in MODULES:
        lines = _code_lines(path)
        for k in range(len(lines) - DUPLICATE_LINES + 1):
            block = tuple(s for s, _ in lines[k : k + DUPLICATE_LINES])
            where = f"{path.relative_to(PACKAGE)}:{lines[k][1]}"
            if block in seen:
                first_path, first_k, first_where = seen[block]
                if first_path != path or k - first_k >= DUPLICATE_LINES:
                    pytest.fail(f"the same {DUPLICATE_LINES} lines at {first_where} and {where}")
            else:
                seen[block] = (path, k, where)
