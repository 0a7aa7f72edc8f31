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


#: The rooms that compute and never touch the file system: files are written by
#: ``_results`` (result files, checkpoints), ``_plot`` (figures) and the command line.
PURE_ROOMS = ("_params", "_physics", "_engine", "_thermal", "_analysis")
#: Methods that write, create or remove files and folders, on any object.
FILE_METHODS = {"write_bytes", "write_text", "mkdir", "touch", "unlink", "rmdir", "savefig", "to_netcdf", "tofile",
                "to_csv", "to_parquet"}
#: Modules whose functions write (every function of those with None).
FILE_FUNCTIONS = {"os": {"replace", "remove", "rename", "makedirs", "mkdir", "unlink", "rmdir", "fdopen"},
                  "shutil": None, "tempfile": None, "np": {"save", "savez", "savetxt"}}
#: Modules of the pure rooms that write files today: the compilation cache's folder and
#: the saved traces of compiled programs, both kept by the engine. The rule holds when
#: this set is empty; the test fails when it grows or when a module here stops writing.
WRITES_TO_MOVE = {"_engine/cache.py", "_engine/traces.py"}


def _file_writes(path: pathlib.Path) -> list[str]:
    """``line: call`` of every call in ``path`` that writes to the file system:
    :data:`FILE_METHODS`, :data:`FILE_FUNCTIONS`, ``open`` in a writing mode."""
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if not isinstance(node, ast.Call):
            continue
        func = node.func
        owner = getattr(func.value, "id", None) if isinstance(func, ast.Attribute) else None
        name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
        if name == "open" and owner is None:
            modes = [a.value for a in node.args[1:2] + [k.value for k in node.keywords if k.arg == "mode"]
                     if isinstance(a, ast.Constant)]
            if any(set(str(m)) & set("wax+") for m in modes):
                found.append(f"{node.lineno}: open(..., {modes[0]!r})")
        elif owner in FILE_FUNCTIONS and (FILE_FUNCTIONS[owner] is None or name in FILE_FUNCTIONS[owner]):
            found.append(f"{node.lineno}: {owner}.{name}")
        elif name in FILE_METHODS and owner not in FILE_FUNCTIONS:
            found.append(f"{node.lineno}: .{name}")
    return found


def test_pure_rooms_write_no_files():
    """params, physics, engine, thermal and analysis compute; writing files is the
    business of the rooms above them (results, plots, the command line)."""
    writers = {}
    for room in PURE_ROOMS:
        for path in sorted((PACKAGE / room).rglob("*.py")):
            if found := _file_writes(path):
                writers[str(path.relative_to(PACKAGE))] = found
    assert set(writers) == WRITES_TO_MOVE, writers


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
