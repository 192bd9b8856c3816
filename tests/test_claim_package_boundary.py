"""The physics package imports nothing of the harness, so the FMUs that ship it cannot reach the build tooling.

The build tooling (header generators, compiler driver, model descriptions) lives in
``harness.fmu_build``; docs/architecture.md draws the packages with every arrow pointing down.
Read from the sources' import statements (every ``import`` and ``from``, lazy ones inside
functions included), so a late import inside a function counts too.
"""
import ast
from pathlib import Path

import double_worm_drive

PACKAGE = Path(double_worm_drive.__file__).resolve().parent


def _imports(path: Path) -> list[str]:
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.append(node.module)
    return found


def test_no_module_of_the_physics_package_imports_the_harness():
    offenders = {str(p.relative_to(PACKAGE)): name for p in PACKAGE.rglob("*.py")
                 for name in _imports(p) if name == "harness" or name.startswith("harness.")}
    assert not offenders, offenders


def test_the_package_holds_no_build_tooling():
    """The generators, the compiler driver and the setup's test binding moved to harness.fmu_build."""
    names = {p.stem for p in PACKAGE.rglob("*.py")}
    assert not names & {"generate", "generate_setup", "toolchain", "setup_compiled", "codegen"}, names
